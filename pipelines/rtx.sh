#!/usr/bin/env bash
# Retransmission: rtprtxsend / rtprtxreceive as rtpbin's aux sender and
# receiver (RTX payload type 99 for 96), NACKs from the jitterbuffer
# (do-retransmission) over AVPF, under Gilbert loss; then without RTX.
#   pipelines/rtx.sh [LOSS_PCT [SECONDS]]     (default 10 6)
set -eu
. "$(dirname "$0")/net-common.sh"
loss=${1:-10} seconds=${2:-6}
echo "== RTX, Gilbert loss $loss%"
"$build/tools/wfnetlab" run --seconds "$seconds" --loss "$loss" --rtx
echo "== no RTX"
"$build/tools/wfnetlab" run --seconds "$seconds" --loss "$loss"
