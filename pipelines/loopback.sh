#!/usr/bin/env bash
# Both ends at once on 127.0.0.1, with Gilbert loss on the mesh RTP path:
# receiver.sh into OUTDIR (mesh.pc2, audio.wav), sender.sh for FRAMES frames
# of the talking head, then a summary of what arrived.
#   pipelines/loopback.sh [-p PORT] [-n FRAMES] [-l LOSS_PCT] [-a opus|l16] [OUTDIR]
# Exits 1 unless at least half the frames and some audio arrived and the PC2
# is complete (its header's frame count matches its size). The receiver ends
# on the sender's RTCP BYE (-t is only the safety net).
set -eu
. "$(dirname "$0")/net-common.sh"
frames=150 loss=5 audio=opus
[ -n "${WF_PORT:-}" ] || port=$((20000 + 10 * (RANDOM % 4000)))
while getopts p:n:l:a: o; do
  case $o in
    p) port=$OPTARG ;; n) frames=$OPTARG ;; l) loss=$OPTARG ;; a) audio=$OPTARG ;;
    *) sed -n '2,6p' "$0"; exit 2 ;;
  esac
done
shift $((OPTIND - 1))
out="${1:-$top/out/loopback}"
here=$(dirname "$0")
rm -f "$out/mesh.pc2" "$out/audio.wav"
seconds=$(( (frames + 29) / 30 + 4 ))
# both bounded in time whatever happens (timeout -k: KILL if TERM is not
# enough); a side that had to be stopped fails the run
timeout -k 2 $((seconds + 10)) \
  "$here/receiver.sh" -p "$port" -a "$audio" -l "$loss" -o "$out" -t "$seconds" &
rpid=$!
sleep 1
ok=1
timeout -k 2 $((seconds + 5)) \
  "$here/sender.sh" -p "$port" -n "$frames" -a "$audio" -k 0 >/dev/null ||
  { echo "loopback: the sender did not finish cleanly"; ok=0; }
wait $rpid || { echo "loopback: the receiver did not finish cleanly"; ok=0; }
# frames from the file size (32-byte PC2 header, 814 vertices of 12 bytes)
# and from the header (int32 sample count at byte 28, written at the end)
size=$(stat -c %s "$out/mesh.pc2" 2>/dev/null || echo 0)
got=$(( size > 32 ? (size - 32) / (12 * 814) : 0 ))
header=$(od -A n -t d4 -j 28 -N 4 "$out/mesh.pc2" 2>/dev/null | tr -d ' ')
asize=$(stat -c %s "$out/audio.wav" 2>/dev/null || echo 0)
echo "mesh: $got of $frames frames in $out/mesh.pc2 (lost ones concealed)," \
  "header count ${header:-none}; audio: $asize bytes in $out/audio.wav"
[ "$ok" = 1 ] && [ "$got" -ge $((frames / 2)) ] && [ "${header:-x}" = "$got" ] &&
  [ "$asize" -gt 100000 ]
