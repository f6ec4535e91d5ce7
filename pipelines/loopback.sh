#!/usr/bin/env bash
# Both ends at once on 127.0.0.1, with Gilbert loss on the mesh RTP path:
# receiver.sh into OUTDIR (mesh.pc2, audio.wav), sender.sh for FRAMES frames
# of the talking head, then a summary of what arrived.
#   pipelines/loopback.sh [-p PORT] [-n FRAMES] [-l LOSS_PCT] [-a opus|l16] [OUTDIR]
# Exits 1 unless at least half the frames and some audio arrived.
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
seconds=$(( (frames + 29) / 30 + 2 ))
"$here/receiver.sh" -p "$port" -a "$audio" -l "$loss" -o "$out" -t "$seconds" &
rpid=$!
sleep 1
"$here/sender.sh" -p "$port" -n "$frames" -a "$audio" -k 0 >/dev/null
wait $rpid
# frames from the file size (32-byte PC2 header, 814 vertices of 12 bytes)
size=$(stat -c %s "$out/mesh.pc2" 2>/dev/null || echo 0)
got=$(( size > 32 ? (size - 32) / (12 * 814) : 0 ))
asize=$(stat -c %s "$out/audio.wav" 2>/dev/null || echo 0)
echo "mesh: $got of $frames frames in $out/mesh.pc2 (lost ones concealed);" \
  "audio: $asize bytes in $out/audio.wav"
[ "$got" -ge $((frames / 2)) ] && [ "$asize" -gt 100000 ]
