#!/usr/bin/env bash
# Lip sync: audio ticks (L16) and the talking head from one rtpbin, the mesh
# RTP path delayed 100 ms more than the audio with 20 ms of jitter (netsim);
# the receiver's rtpbin aligns them from the sender reports. Prints the
# measured onsets and offsets (docs/streaming.md).
#   pipelines/lipsync.sh [SECONDS]
set -eu
. "$(dirname "$0")/net-common.sh"
"$build/tools/wfnetlab" run --seconds "${1:-8}" --audio --delay 100 --jitter 20 --latency 300
