#!/usr/bin/python3
"""Receives the grid animation over RTP (udpsrc ! gilbertloss ! rtpjitterbuffer
! rtpwfdepay ! wfdec ! appsink) and checks it against its own generator:
faces, decoded positions within the quantiser's bound, continuous frame
numbers, lost frames marked concealed.
Usage: receiver.py FRAMES [LOSS_PERCENT [SEED]]; prints "port N" first."""
import sys
import gi
gi.require_version("Gst", "1.0")
gi.require_version("GstApp", "1.0")
gi.require_version("GstWireframe", "1.0")
from gi.repository import Gst, GstApp, GstWireframe as Wf
import grid

Gst.init(None)
frames = int(sys.argv[1]) if len(sys.argv) > 1 else 100
loss = float(sys.argv[2]) if len(sys.argv) > 2 else 0.0
seed = int(sys.argv[3]) if len(sys.argv) > 3 else 1
bound = grid.RANGE / (grid.LEVELS - 1) * 1.01 + 1e-6  # half a quantiser step

pipeline = Gst.parse_launch(
    "udpsrc name=udp address=127.0.0.1 port=0 caps=\"application/x-rtp,"
    "media=application,clock-rate=90000,encoding-name=X-WIREFRAME,payload=96\" ! "
    f"gilbertloss loss-rate={loss} burst-length=2 seed={seed} ! "
    "rtpjitterbuffer latency=200 do-lost=true ! rtpwfdepay ! wfdec ! "
    "appsink name=sink sync=false")
sink = pipeline.get_by_name("sink")
pipeline.set_state(Gst.State.PLAYING)
print("port", pipeline.get_by_name("udp").get_property("port"), flush=True)

info = None
last = delta = None
received = concealed = drifting = checked = bad = gaps = 0
last_k, max_err = -1, 0.0
while True:
    sample = sink.try_pull_sample((3 if received else 60) * Gst.SECOND)
    if sample is None:
        break
    buf = sample.get_buffer()
    if info is None:
        # everything about the stream comes from the caps
        info = Wf.Info.new_from_caps(sample.get_caps())
        m = info.model
        if (m.get_n_nodes() != 1 or m.get_node_name(0) != "grid"
                or m.get_node_faces(0) != grid.faces()):
            sys.exit("the received model differs from the sent one")
        print(f'model: node "grid", {info.n_vertices} vertices, '
              f"{len(grid.faces()) // 3} faces, equal to the sender's")
    meta = Wf.buffer_get_frame_meta(buf)
    if meta is None or buf.offset == Gst.BUFFER_OFFSET_NONE:
        sys.exit("a frame without number or meta")
    if last is not None and buf.offset != last + 1:
        print(f"frame number {buf.offset} after {last}", file=sys.stderr)
        gaps += 1
    last = buf.offset
    received += 1
    if meta.concealed:
        concealed += 1
        continue
    k = meta.coded_number  # the sender's frame; numbers follow it one to one
    if delta is None:
        delta = k - buf.offset
    elif k != (buf.offset + delta) & 0xffff:
        print(f"frame {buf.offset} is coded frame {k}", file=sys.stderr)
        bad += 1
    last_k = k
    if meta.drift:
        drifting += 1
    else:
        got = info.read_positions(buf, 0)
        err = max(abs(a - b) for a, b in zip(got, grid.frame(k)))
        max_err = max(max_err, err)
        bad += err > bound
        checked += 1
    if last_k == frames - 1:
        break
pipeline.set_state(Gst.State.NULL)
print(f"frames {received} (numbers continuous: {'no' if gaps else 'yes'}), "
      f"concealed {concealed}, drifting {drifting}, checked {checked}: "
      f"max error {max_err:.6f} (bound {bound:.6f})")
if bad or gaps or received < frames * 8 // 10 or checked == 0 or (loss > 0 and concealed == 0):
    sys.exit("receiver checks failed")
