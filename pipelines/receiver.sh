#!/usr/bin/env bash
# Receiver: rtpbin (AVPF, jitterbuffer with do-lost=true, keyframe requests as
# RTCP PLI), rtpwfdepay ! wfdec and the audio. With -o DIR the decoded mesh
# goes to DIR/mesh.pc2 (wfsink) and the audio to DIR/audio.wav; without it
# the mesh is drawn (wfrender) and the audio played. -l PCT puts gilbertloss
# (mean burst -b, default 3) on the mesh RTP path; -t SECONDS stops it.
# It runs in tools/wfnetlab play, which ends it once the mesh and audio
# sinks have had EOS (rtpbin never ends the RTCP output of a receive-only
# session, so the pipeline never reaches EOS as a whole, and gst-launch-1.0
# would never return): after -t SECONDS or an interrupt it sends EOS into
# the pipeline first, then stops it, so wfsink writes the PC2 frame count.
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
    *) sed -n '2,15p' "$0"; exit 2 ;;
  esac
done
lossel=""
[ "$loss" != 0 ] && lossel="gilbertloss loss-rate=$loss burst-length=$burst mark-discont=false !"
if [ -n "$out" ]; then
  mkdir -p "$out"
  msink="wfsink name=msink location=$out/mesh.pc2 sync=true"
  asink="wavenc ! filesink name=asink location=$out/audio.wav"
else
  msink="wfrender ! videoconvert ! autovideosink name=msink"
  asink="autoaudiosink name=asink"
fi
case $audio in
  opus) acaps=$opus_caps adec="rtpopusdepay ! opusdec" ;;
  l16) acaps=$l16_caps adec="rtpL16depay" ;;
  none) acaps="" ;;
  *) echo "receiver.sh: -a opus|l16|none" >&2; exit 2 ;;
esac
audio_part=""
if [ -n "$acaps" ]; then
  # one line: the whole command goes through eval
  audio_part="udpsrc address=$host port=$((port + 2)) caps=\"$acaps\" ! rb.recv_rtp_sink_1"
  audio_part="$audio_part udpsrc address=$host port=$((port + 3)) ! rb.recv_rtcp_sink_1"
  audio_part="$audio_part rb.send_rtcp_src_1 ! udpsink host=$host port=$((port + 7)) sync=false async=false"
  audio_part="$audio_part rb.recv_rtp_src_1_${audio_ssrc}_97 ! $adec ! audioconvert ! $asink"
fi
eos="--eos-on msink"
[ -n "$acaps" ] && eos="$eos --eos-on asink"
timeout=""
[ -n "$seconds" ] && timeout="--timeout $seconds"
cmd="$build/tools/wfnetlab play $eos $timeout --end-on-bye rb -- rtpbin name=rb rtp-profile=avpf latency=$latency do-lost=true buffer-mode=$bmode \
  add-reference-timestamp-meta=true \
  udpsrc address=$host port=$port caps=\"$mesh_caps,rtcp-fb-nack-pli=(boolean)true\" ! \
    $lossel rb.recv_rtp_sink_0 \
  udpsrc address=$host port=$((port + 1)) ! rb.recv_rtcp_sink_0 \
  rb.send_rtcp_src_0 ! udpsink host=$host port=$((port + 5)) sync=false async=false \
  rb.recv_rtp_src_0_${mesh_ssrc}_96 ! rtpwfdepay ! wfdec ! $msink \
  $audio_part"
eval "exec $cmd"
