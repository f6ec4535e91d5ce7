#!/usr/bin/env bash
# The loss experiment: mean PSNR of the talking head over RTP at 0, 5, 10,
# 20% Gilbert loss (b = 3) for I-frames never / every 30 / every 8 frames,
# with and without keyframe requests (PLI) and ULP FEC 100%. Each cell is
# SEEDS sessions with loss seeds 1..SEEDS, printed as mean +- sd, then the
# CSV of every session. 48 x SEEDS sessions, 8 at a time: with the defaults
# (12 s, 5 seeds) about 7 minutes on 2 cores.
#   pipelines/experiment-loss.sh [SECONDS_PER_SESSION [SEEDS]]   (default 12 5)
set -eu
. "$(dirname "$0")/net-common.sh"
"$build/tools/wfnetlab" table --seconds "${1:-12}" --seeds "${2:-5}" --fec 100
