#!/usr/bin/env bash
# Keyframe requests: a 200 ms burst of lost mesh packets at 2 s. With AVPF and
# rtcp-fb-nack-pli, wfdec's request becomes an RTCP PLI and wfenc codes an
# I-frame; without, the decoder drifts until the next periodic I-frame. Each
# at RTT 0 and 100 ms (the mesh path delayed 100 ms).
#   pipelines/keyframe.sh [SECONDS]
set -eu
. "$(dirname "$0")/net-common.sh"
seconds=${1:-5}
for delay in 0 100; do
  for opts in "--pli" "--key-int 30" "--key-int 0"; do
    echo "== RTT $delay ms, $opts"
    "$build/tools/wfnetlab" run --seconds "$seconds" --drop-at 2 --drop-ms 200 --delay "$delay" $opts
  done
done
