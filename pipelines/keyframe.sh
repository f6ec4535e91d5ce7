#!/usr/bin/env bash
# Keyframe requests: a 200 ms burst of lost mesh packets at 2 s. With AVPF and
# rtcp-fb-nack-pli, wfdec's request becomes an RTCP PLI and wfenc codes an
# I-frame; without, the decoder drifts until the next periodic I-frame.
#   pipelines/keyframe.sh [SECONDS]
set -eu
. "$(dirname "$0")/net-common.sh"
seconds=${1:-5}
for opts in "--pli" "--key-int 30" "--key-int 0"; do
  echo "== $opts"
  "$build/tools/wfnetlab" run --seconds "$seconds" --drop-at 2 --drop-ms 200 $opts
done
