#!/usr/bin/env bash
# Sender: the talking head (or a mesh + animation file) ! wfenc ! rtpwfpay and
# audio ticks in step with its mouth (Opus or L16) in one rtpbin (one CNAME),
# RTP and RTCP over UDP to 127.0.0.1, RTCP from the receiver back in. AVPF, so
# a receiver's PLI makes wfenc code an I-frame. An I-frame (with the model
# before it) every KEYINT frames, default 30 (1 s), so that a receiver
# without RTCP feedback that starts at any time decodes within a second;
# -k 0 for I-frames only at the start and on request (PLI).
#   pipelines/sender.sh [-p PORT] [-n FRAMES] [-k KEYINT] [-a opus|l16|none]
#                       [-m MESH.obj -c ANIM.pc2]
set -eu
. "$(dirname "$0")/net-common.sh"
frames=-1 keyint=30 audio=opus mesh="" anim=""
while getopts p:n:k:a:m:c: o; do
  case $o in
    p) port=$OPTARG ;; n) frames=$OPTARG ;; k) keyint=$OPTARG ;;
    a) audio=$OPTARG ;; m) mesh=$OPTARG ;; c) anim=$OPTARG ;;
    *) sed -n '2,11p' "$0"; exit 2 ;;
  esac
done
# gst-launch quoting for file names (spaces, quotes)
q() { printf '"%s"' "$(printf '%s' "$1" | sed 's/["\\]/\\&/g')"; }
if [ -n "$mesh" ]; then
  src="wfsrc mesh-location=$(q "$mesh") animation-location=$(q "$anim") num-buffers=$frames"
else
  src="wftestsrc num-buffers=$frames"
fi
seconds=""
[ "$frames" -ge 0 ] && seconds=$(( (frames + 29) / 30 ))
set -- --recipe "$recipes/sender.pipeline" --set host=$host --set port=$port \
  --set keyint="$keyint" --set mesh_src="$src" --eos-on mrtp
case $audio in
  opus) aenc="audioconvert ! audioresample ! opusenc ! rtpopuspay" ;;
  l16) aenc="audioconvert ! rtpL16pay" ;;
  none) aenc="" ;;
  *) echo "sender.sh: -a opus|l16|none" >&2; exit 2 ;;
esac
abuffers=-1
[ -n "$seconds" ] && abuffers=$(( seconds * 100 ))
if [ -n "$aenc" ]; then
  set -- "$@" --recipe "$recipes/sender-audio.pipeline" --set audio_enc="$aenc" \
    --set asrc_props="num-buffers=$abuffers" --eos-on artp
fi
# wfplay ends the pipeline once the RTP sinks have had EOS (and the BYE is
# out): rtpbin does not always end its RTCP output after the BYE, so
# gst-launch-1.0 -e could wait forever; an interrupt sends EOS first, as
# gst-launch -e does.
exec "$build/tools/wfplay" "$@"
