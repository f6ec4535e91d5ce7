#!/usr/bin/env bash
# ULP FEC (rtpulpfecenc in the sender's rtpbin, rtpulpfecdec after the
# receiver's jitterbuffer with rtpbin's rtpstorage) on the talking head under
# Gilbert loss, sender and receiver in one process (tools/wfnetlab). Prints
# frames, recovered packets and mean PSNR, then the same without FEC.
#   pipelines/fec.sh [LOSS_PCT [FEC_PCT [SECONDS]]]     (default 10 100 6)
set -eu
. "$(dirname "$0")/net-common.sh"
loss=${1:-10} fec=${2:-100} seconds=${3:-6}
echo "== ULP FEC $fec%, Gilbert loss $loss% (b = 3)"
"$build/tools/wfnetlab" run --seconds "$seconds" --loss "$loss" --fec "$fec"
echo "== no FEC, the same loss"
"$build/tools/wfnetlab" run --seconds "$seconds" --loss "$loss"
