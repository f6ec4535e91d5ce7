#!/usr/bin/env bash
# The loss experiment: mean PSNR of the talking head over RTP at 0, 5, 10,
# 20% Gilbert loss (b = 3) for I-frames never / every 30 / every 8 frames,
# with and without keyframe requests (PLI) and ULP FEC. Prints a table and
# the CSV. 48 sessions, run 8 at a time.
#   pipelines/experiment-loss.sh [SECONDS_PER_SESSION]     (default 20)
set -eu
. "$(dirname "$0")/net-common.sh"
"$build/tools/wfnetlab" table --seconds "${1:-20}" --fec 100
