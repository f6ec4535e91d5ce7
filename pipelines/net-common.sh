# Shared settings of the network scripts (sourced, not run).
# Ports from a base P: mesh RTP P, mesh RTCP P+1, audio RTP P+2, audio RTCP
# P+3 (sender -> receiver); receiver RTCP back to the sender on P+5 (mesh)
# and P+7 (audio). Everything on 127.0.0.1.
top=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build="${WF_BUILD_DIR:-$top/build}"
export GST_PLUGIN_PATH="$build/gst${GST_PLUGIN_PATH:+:$GST_PLUGIN_PATH}"
export GST_REGISTRY="${GST_REGISTRY:-$build/net-registry.bin}"
host=127.0.0.1
port="${WF_PORT:-5000}"
# RFC 6051 rapid sync: both streams carry the NTP-64 header extension (the
# payloaders add it when the caps after them name it), and the receiver's
# caps announce it, so its rtpbin syncs from the first packets instead of
# waiting for sender reports.
ntp64="extmap-1=(string)urn:ietf:params:rtp-hdrext:ntp-64"
ntp64_caps="application/x-rtp,$ntp64"
mesh_caps="application/x-rtp,media=application,clock-rate=90000,encoding-name=X-WIREFRAME,payload=96,$ntp64"
opus_caps="application/x-rtp,media=audio,clock-rate=48000,encoding-name=OPUS,payload=97,$ntp64"
l16_caps="application/x-rtp,media=audio,clock-rate=48000,encoding-name=L16,channels=1,payload=97,$ntp64"
# audiotestsrc starts tick n one buffer (samplesperbuffer) before n*interval;
# timestamp-offset of one buffer (480 samples = 10 ms) puts the ticks on the
# talking head's 0.3 s syllable grid. A live audiotestsrc ignores the offset,
# so the sources are not live and the sender's udpsinks pace them.
ticks="audiotestsrc wave=ticks tick-interval=300000000 freq=1000 volume=0.8 samplesperbuffer=480 timestamp-offset=10000000"
# Fixed SSRCs, so that the receiver's gst-launch line can name rtpbin's
# output pads (recv_rtp_src_SESSION_SSRC_PT).
mesh_ssrc=1111
audio_ssrc=2222
