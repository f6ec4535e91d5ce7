#!/usr/bin/env bash
# Retransmission: rtprtxsend / rtprtxreceive as rtpbin's aux sender and
# receiver (RTX payload type 99 for 96, SSRC 1112 for 1111), NACKs from the
# jitterbuffer (do-retransmission) over AVPF, under Gilbert loss, I-frames
# every 30 frames. wfnetlab runs the same session without RTX (same loss
# seed) at the same time and prints both; exits 1 unless packets came back in
# time and the PSNR is higher with RTX (docs/streaming.md).
#   pipelines/rtx.sh [LOSS_PCT [SECONDS [SEED]]]     (default 10 6 1)
set -eu
. "$(dirname "$0")/net-common.sh"
loss=${1:-10} seconds=${2:-6} seed=${3:-1}
"$build/tools/wfnetlab" run --seconds "$seconds" --loss "$loss" --seed "$seed" \
  --rtx --key-int 30 --latency 300 --expect-rtx-recovery
