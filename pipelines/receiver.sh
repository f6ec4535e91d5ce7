#!/usr/bin/env bash
# Receiver: rtpbin (AVPF, jitterbuffer with do-lost=true, keyframe requests as
# RTCP PLI), rtpwfdepay ! wfdec and the audio. With -o DIR the decoded mesh
# goes to DIR/mesh.pc2 (wfsink) and the audio to DIR/audio.wav; without it
# the mesh is drawn (wfrender) and the audio played. -l PCT puts gilbertloss
# (mean burst -b, default 3) on the mesh RTP path; -t SECONDS stops it.
# It runs in tools/wfplay, which ends it once the mesh and audio sinks have
# had EOS (rtpbin never ends the RTCP output of a receive-only session, so
# the pipeline never reaches EOS as a whole, and gst-launch-1.0 would never
# return): after -t SECONDS or an interrupt it sends EOS into the pipeline
# first, then stops it, so wfsink writes the PC2 frame count.
# -B sets rtpbin's buffer-mode (default slave; synced when the sender's and
# receiver's clocks are in step, e.g. one host or NTP/PTP: lip sync is then
# exact from the first frame instead of settling over the first second).
#   pipelines/receiver.sh [-p PORT] [-a opus|l16|none] [-o DIR] [-l PCT] [-b B]
#                         [-t SECONDS] [-L LATENCY_MS] [-B BUFFER_MODE]
set -eu
. "$(dirname "$0")/net-common.sh"
audio=opus out="" loss=0 burst=3 seconds="" latency=200 bmode=slave
while getopts p:a:o:l:b:t:L:B: o; do
  case $o in
    p) port=$OPTARG ;; a) audio=$OPTARG ;; o) out=$OPTARG ;; l) loss=$OPTARG ;;
    b) burst=$OPTARG ;; t) seconds=$OPTARG ;; L) latency=$OPTARG ;;
    B) bmode=$OPTARG ;;
    *) sed -n '2,16p' "$0"; exit 2 ;;
  esac
done
lossel=""
[ "$loss" != 0 ] && lossel="gilbertloss loss-rate=$loss burst-length=$burst mark-discont=false !"
# gst-launch quoting for file names (spaces, quotes)
q() { printf '"%s"' "$(printf '%s' "$1" | sed 's/["\\]/\\&/g')"; }
if [ -n "$out" ]; then
  mkdir -p "$out"
  msink="wfsink name=msink location=$(q "$out/mesh.pc2") sync=true"
  asink="wavenc ! filesink name=asink location=$(q "$out/audio.wav")"
else
  msink="wfrender ! videoconvert ! autovideosink name=msink"
  asink="autoaudiosink name=asink"
fi
set -- --recipe "$recipes/receiver.pipeline" --set host=$host --set port=$port \
  --set latency="$latency" --set buffer_mode="$bmode" --set mesh_path="$lossel" \
  --set mesh_sink="$msink" --eos-on msink
case $audio in
  opus) set -- "$@" --recipe "$recipes/receiver-audio.pipeline" --set audio_sink="$asink" \
          --eos-on asink ;;
  l16) set -- "$@" --recipe "$recipes/receiver-audio.pipeline" --set audio_sink="$asink" \
         --set audio_caps="encoding-name=L16,channels=1" --set audio_dec=rtpL16depay \
         --eos-on asink ;;
  none) ;;
  *) echo "receiver.sh: -a opus|l16|none" >&2; exit 2 ;;
esac
[ -n "$seconds" ] && set -- "$@" --timeout "$seconds"
exec "$build/tools/wfplay" "$@" --end-on-bye rb
