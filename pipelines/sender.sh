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
if [ -n "$mesh" ]; then
  src="wfsrc mesh-location=$mesh animation-location=$anim num-buffers=$frames"
else
  src="wftestsrc num-buffers=$frames"
fi
seconds=""
[ "$frames" -ge 0 ] && seconds=$(( (frames + 29) / 30 ))
case $audio in
  opus) apay="audioconvert ! audioresample ! opusenc ! rtpopuspay pt=97 ssrc=$audio_ssrc ! $ntp64_caps" ;;
  l16) apay="audioconvert ! rtpL16pay pt=97 ssrc=$audio_ssrc ! $ntp64_caps" ;;
  none) apay="" ;;
  *) echo "sender.sh: -a opus|l16|none" >&2; exit 2 ;;
esac
abuffers=-1
[ -n "$seconds" ] && abuffers=$(( seconds * 100 ))
audio_part=""
if [ -n "$apay" ]; then
  audio_part="$ticks num-buffers=$abuffers ! audio/x-raw,rate=48000,channels=1 ! $apay ! rb.send_rtp_sink_1
    rb.send_rtp_src_1 ! udpsink name=artp host=$host port=$((port + 2))
    rb.send_rtcp_src_1 ! udpsink host=$host port=$((port + 3)) sync=false async=false
    udpsrc address=$host port=$((port + 7)) ! rb.recv_rtcp_sink_1"
fi
eos="--eos-on mrtp"
[ -n "$apay" ] && eos="$eos --eos-on artp"
# rtcp-sync-send-time=false: sender reports map capture times, so streams
# from sources with different latencies stay in step. wfnetlab play ends the
# pipeline once the RTP sinks have had EOS (and the BYE is out): rtpbin does
# not always end its RTCP output after the BYE, so gst-launch-1.0 -e could
# wait forever; an interrupt sends EOS first, as gst-launch -e does.
exec "$build/tools/wfnetlab" play $eos -- rtpbin name=rb rtp-profile=avpf rtcp-sync-send-time=false \
  $src ! wfenc key-int-max="$keyint" ! rtpwfpay pt=96 ssrc=$mesh_ssrc config-interval=-1 ! $ntp64_caps ! rb.send_rtp_sink_0 \
  rb.send_rtp_src_0 ! udpsink name=mrtp host=$host port=$port \
  rb.send_rtcp_src_0 ! udpsink host=$host port=$((port + 1)) sync=false async=false \
  udpsrc address=$host port=$((port + 5)) ! rb.recv_rtcp_sink_0 \
  $audio_part
