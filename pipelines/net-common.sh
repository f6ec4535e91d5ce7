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
# The sender's and receiver's pipelines are the recipes sender.pipeline,
# sender-audio.pipeline, receiver.pipeline and receiver-audio.pipeline
# (their settings are there, shared with tools/wfnetlab); sender.sh and
# receiver.sh run them in tools/wfplay with these scripts' options.
recipes="$top/pipelines"
# Fixed SSRCs (in the recipes), so that the receiver's pipeline can name
# rtpbin's output pads (recv_rtp_src_SESSION_SSRC_PT).
mesh_ssrc=1111
audio_ssrc=2222
