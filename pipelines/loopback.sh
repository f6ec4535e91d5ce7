#!/usr/bin/env bash
# Both ends at once on 127.0.0.1, with Gilbert loss on the mesh RTP path:
# receiver.sh into OUTDIR (mesh.pc2, audio.wav), sender.sh for FRAMES frames
# of the talking head, then a summary of what arrived.
#   pipelines/loopback.sh [-p PORT] [-n FRAMES] [-l LOSS_PCT] [-a opus|l16] [OUTDIR]
set -eu
. "$(dirname "$0")/net-common.sh"
frames=150 loss=5 audio=opus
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
ls -l "$out/mesh.pc2" "$out/audio.wav"
