#!/usr/bin/env bash
# Lip sync on the paths users take: audio ticks (L16) and the talking head
# from one rtpbin with RFC 6051 NTP-64 on both streams; the receiver's rtpbin
# aligns them. Conditions: the mesh path 100 and 300 ms slower than the
# audio, the audio path 100 and 300 ms slower than the mesh (±10 ms jitter
# on both paths), and a receiver joining 5 s late. Each run prints the
# offsets as played (mouth onset - tick onset) for its first 3 s and its
# steady state; a run that is off by more than LIMIT ms (default 45, the
# ITU-R BT.1359 detectability threshold) or matches fewer than 3 onsets
# fails, and so does the script. -b sets the receiver's rtpbin buffer-mode:
# slave (rtpbin's default, the skew estimated from arrivals: the first
# second is up to ~35 ms off while it settles) or synced (the sender's and
# receiver's clocks in step, as on one host or with NTP/PTP: within a
# millisecond from the first onset).
#   pipelines/lipsync.sh [-s SECONDS] [-r RUNS] [-m LIMIT_MS] [-c CONDITION]
#                        [-b slave|synced|none]
# CONDITION: mesh100 mesh300 audio100 audio300 join5 (default: all).
set -eu
. "$(dirname "$0")/net-common.sh"
seconds=12 runs=1 limit=45 only="" mode=slave
while getopts s:r:m:c:b: o; do
  case $o in
    s) seconds=$OPTARG ;; r) runs=$OPTARG ;; m) limit=$OPTARG ;; c) only=$OPTARG ;;
    b) mode=$OPTARG ;;
    *) sed -n '2,19p' "$0"; exit 2 ;;
  esac
done
declare -A cond=(
  [mesh100]="--delay 100 --jitter 10 --audio-jitter 10"
  [mesh300]="--delay 300 --jitter 10 --audio-jitter 10"
  [audio100]="--audio-delay 100 --audio-jitter 10 --jitter 10"
  [audio300]="--audio-delay 300 --audio-jitter 10 --jitter 10"
  [join5]="--join-at 5 --key-int 30 --jitter 10 --audio-jitter 10"
)
rc=0
for name in mesh100 mesh300 audio100 audio300 join5; do
  [ -n "$only" ] && [ "$only" != "$name" ] && continue
  for r in $(seq 1 "$runs"); do
    extra=""
    [ "$name" = join5 ] && extra="--seconds $((seconds + 5))"
    out=$("$build/tools/wfnetlab" run --seconds "$seconds" $extra --audio --latency 500 --buffer-mode "$mode" \
      ${cond[$name]} --expect-max-sync "$limit" 2>&1) || rc=1
    echo "$out" | sed -n "s/^lipsync-\(first-3s\|steady\): /$name run $r \1: /p"
    echo "$out" | grep -E "^(FAIL|join:)" | sed "s/^/$name run $r /" || true
  done
done
exit $rc
