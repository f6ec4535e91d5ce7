#!/usr/bin/env bash
# RTSP: tools/wfrtspserver serves the talking head (pay1, rtpwfpay) and its
# audio ticks (pay0, Opus) from one shared media on 127.0.0.1; N rtspsrc
# clients (default 10) play it at once, each decoding the mesh into
# OUTDIR/clientK.pc2 (wfsink) and the audio into a fakesink. Prints the
# frames each client decoded; exits 1 unless every client decoded at least
# MIN frames (default: 1 s worth).
#   pipelines/rtsp.sh [-n CLIENTS] [-t SECONDS] [-m MIN] [OUTDIR]
set -eu
. "$(dirname "$0")/net-common.sh"
clients=10 seconds=5 min=30
while getopts n:t:m: o; do
  case $o in
    n) clients=$OPTARG ;; t) seconds=$OPTARG ;; m) min=$OPTARG ;;
    *) sed -n '2,9p' "$0"; exit 2 ;;
  esac
done
shift $((OPTIND - 1))
out="${1:-$top/out/rtsp}"
mkdir -p "$out"
rm -f "$out"/client*.pc2
fifo=$(mktemp -u); mkfifo "$fifo"
"$build/tools/wfrtspserver" --seconds $((seconds + 10)) >"$fifo" &
server=$!
read -r url <"$fifo"; rm -f "$fifo"
echo "server: $url"
pids=""
for i in $(seq 1 "$clients"); do
  gst-launch-1.0 -q rtspsrc location="$url" latency=200 name=s \
    s. ! application/x-rtp,media=application ! rtpwfdepay ! wfdec ! \
      wfsink location="$out/client$i.pc2" \
    s. ! application/x-rtp,media=audio ! rtpopusdepay ! opusdec ! fakesink &
  pids="$pids $!"
done
sleep "$seconds"
for p in $pids; do kill -INT "$p" 2>/dev/null || true; done
sleep 1
for p in $pids; do kill -TERM "$p" 2>/dev/null || true; wait "$p" 2>/dev/null || true; done
kill -TERM "$server" 2>/dev/null || true
wait "$server" 2>/dev/null || true
# frames from the file size (a stopped wfsink may not patch the PC2 count):
# 32-byte header, 12 bytes per vertex, 814 vertices
fail=0
for i in $(seq 1 "$clients"); do
  size=$(stat -c %s "$out/client$i.pc2" 2>/dev/null || echo 0)
  frames=$(( size > 32 ? (size - 32) / (12 * 814) : 0 ))
  echo "client $i: $frames frames decoded"
  [ "$frames" -ge "$min" ] || fail=1
done
exit $fail
