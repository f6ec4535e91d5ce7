#!/usr/bin/env bash
# RTSP: tools/wfrtspserver serves the talking head (pay1, rtpwfpay) and its
# audio ticks (pay0, Opus) from one shared media on 127.0.0.1; N rtspsrc
# clients (default 10) play it at once, each decoding the mesh into
# OUTDIR/clientK.pc2 (wfsink) and the audio into a fakesink. Prints the
# frames each client decoded; exits 1 unless every client ended cleanly and
# decoded at least MIN frames (default: 1 s worth) into a complete PC2.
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
"$build/tools/wfrtspserver" --seconds $((seconds + 30)) >"$fifo" &
server=$!
read -r url <"$fifo"; rm -f "$fifo"
echo "server: $url"
pids=""
# each client ends itself SECONDS after its first mesh and audio buffers,
# however long its RTSP setup took (wfplay sends EOS, waits for it at the
# sinks and stops, so wfsink writes the PC2 frame count); one that has no
# data 20 s on is ended anyway and fails the count below
for i in $(seq 1 "$clients"); do
  "$build/tools/wfplay" --for "$seconds" --timeout $((seconds + 20)) --eos-on m --eos-on a -- \
    rtspsrc location="$url" latency=200 name=s \
    s. ! application/x-rtp,media=application ! rtpwfdepay ! wfdec ! \
      wfsink name=m location="$out/client$i.pc2" \
    s. ! application/x-rtp,media=audio ! rtpopusdepay ! opusdec ! fakesink name=a &
  pids="$pids $!"
done
fail=0
for p in $pids; do wait "$p" || fail=1; done
kill -TERM "$server" 2>/dev/null || true
wait "$server" 2>/dev/null || true
# frames from the PC2 header (int32 sample count at byte 28), checked
# against the file size (32-byte header, 12 bytes per vertex, 814 vertices)
for i in $(seq 1 "$clients"); do
  f="$out/client$i.pc2"
  size=$(stat -c %s "$f" 2>/dev/null || echo 0)
  frames=$(od -A n -t d4 -j 28 -N 4 "$f" 2>/dev/null | tr -d ' ')
  echo "client $i: ${frames:-0} frames decoded"
  [ "${frames:-0}" -ge "$min" ] && [ "$size" -eq $((32 + frames * 12 * 814)) ] || fail=1
done
exit $fail
