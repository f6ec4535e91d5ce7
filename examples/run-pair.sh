#!/usr/bin/env bash
# Runs an example receiver and sender against each other on 127.0.0.1:
#   run-pair.sh RECEIVER SENDER FRAMES LOSS_PERCENT [SEED]
# The receiver binds a free port and prints "port N"; the sender sends to it.
# Exit status: the receiver's (its checks), or 1 when the sender failed.
set -u
recv=$1 send=$2 frames=$3 loss=$4 seed=${5:-3}
out=$(mktemp)
trap 'rm -f "$out"' EXIT
$recv "$frames" "$loss" "$seed" >"$out" &
rpid=$!
port=""
for _ in $(seq 1200); do  # up to 120 s: a sanitizer build scans plugins in-process
  port=$(sed -n 's/^port \([0-9]*\)$/\1/p' "$out")
  [ -n "$port" ] && break
  kill -0 $rpid 2>/dev/null || break
  sleep 0.1
done
if [ -z "$port" ]; then
  echo "the receiver did not start"; cat "$out"; kill $rpid 2>/dev/null; exit 1
fi
$send "$port" "$frames"
src=$?
[ $src -ne 0 ] && kill $rpid 2>/dev/null
wait $rpid
rrc=$?
cat "$out"
[ $src -ne 0 ] && { echo "sender failed"; exit 1; }
exit $rrc
