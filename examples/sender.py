#!/usr/bin/python3
"""Sends the grid animation over RTP: appsrc ! wfenc ! rtpwfpay ! udpsink.
Usage: sender.py PORT [FRAMES]"""
import sys
import gi
gi.require_version("Gst", "1.0")
gi.require_version("GstApp", "1.0")
gi.require_version("GstWireframe", "1.0")
from gi.repository import Gst, GstApp, GstWireframe as Wf  # noqa: F401 (GstApp: appsrc methods)
import grid

Gst.init(None)
port = sys.argv[1] if len(sys.argv) > 1 else "5004"
frames = int(sys.argv[2]) if len(sys.argv) > 2 else 100

# the model: a named node, its reference positions and its faces
model = Wf.Model.new()
model.add_node("grid", grid.frame(0), grid.faces(), None)
info = Wf.Info.new(model, grid.FPS, 1)

pipeline = Gst.parse_launch(f"appsrc name=src format=time ! {grid.ENCODER} ! "
                            f"rtpwfpay config-interval=-1 ! udpsink host=127.0.0.1 port={port}")
src = pipeline.get_by_name("src")
src.set_caps(info.to_caps())
pipeline.set_state(Gst.State.PLAYING)

for k in range(frames):
    buf = info.new_buffer(grid.frame(k))
    buf.pts = Gst.util_uint64_scale(k, Gst.SECOND, grid.FPS)
    buf.duration = Gst.SECOND // grid.FPS
    src.emit("push-buffer", buf)
src.emit("end-of-stream")
msg = pipeline.get_bus().timed_pop_filtered(Gst.CLOCK_TIME_NONE,
                                            Gst.MessageType.EOS | Gst.MessageType.ERROR)
pipeline.set_state(Gst.State.NULL)
print(f"sent {frames} frames")
sys.exit(msg.type == Gst.MessageType.ERROR)
