#!/usr/bin/env bash
# The main job on the built-in talking head, no files needed:
# installs what is missing, builds, prints the coding figures (wfcodec bench),
# codes, decodes and measures the talking head in GStreamer
# (wftestsrc ! wfenc ! wfdec ! wfcompare), renders it to a WebM video and a
# PNG snapshot, and prints where they are. With a display it also opens a
# window.
#   pipelines/demo.sh [OUTDIR]      (default: ./out)
# WF_DEMO_FRAMES=N shortens the run (default 764); WF_SKIP_BUILD=1 uses the
# build in $WF_BUILD_DIR (default ./build) as it is.
set -eu
top=$(cd "$(dirname "$0")/.." && pwd)
build="${WF_BUILD_DIR:-$top/build}"
frames="${WF_DEMO_FRAMES:-764}"
if [ "${WF_SKIP_BUILD:-0}" != 1 ]; then
  . "$top/tests/deps.sh"
  wf_install_deps
  [ -f "$build/build.ninja" ] || meson setup "$build" "$top" >/dev/null
  ninja -C "$build" >/dev/null
fi
out="${1:-$top/out}"
mkdir -p "$out"

echo "== wfcodec bench: the talking head, $frames frames, 256 levels, I-frame only first"
"$build/tools/wfcodec" bench --frames "$frames"

export GST_PLUGIN_PATH="$build/gst${GST_PLUGIN_PATH:+:$GST_PLUGIN_PATH}"
export GST_REGISTRY="${GST_REGISTRY:-$build/demo-registry.bin}"

echo "== wftestsrc ! wfenc ! wfdec ! wfcompare (the GStreamer round trip)"
gst-launch-1.0 -m wftestsrc num-buffers="$frames" ! tee name=t \
  t. ! queue ! cmp.sink_ref \
  t. ! queue ! wfenc ! wfdec ! cmp.sink \
  wfcompare name=cmp post-messages=false ! fakesink 2>&1 |
  grep -o 'wfcompare-summary.*' | tr ',' '\n' | grep -E 'frames=|mean-psnr|kg-error|max-error' | sed 's/^ */   /'

echo "== wftestsrc ! wfenc ! wfdec ! wfrender -> $out/talking-head.webm"
gst-launch-1.0 -q wftestsrc num-buffers="$frames" ! wfenc ! wfdec ! wfrender hidden-lines=true ! \
  videoconvert ! vp8enc deadline=1 ! webmmux ! filesink location="$out/talking-head.webm"

snap_at=$(( frames > 100 ? 100 : frames - 1 ))
echo "== snapshot of frame $snap_at -> $out/talking-head.png"
snap=$(mktemp -d)
gst-launch-1.0 -q wftestsrc num-buffers=$((snap_at + 1)) ! wfenc ! wfdec ! wfrender hidden-lines=true ! \
  videoconvert ! pngenc ! multifilesink location="$snap/%03d.png"
mv "$snap/$(printf %03d "$snap_at").png" "$out/talking-head.png"
rm -rf "$snap"
ls -l "$out/talking-head.webm" "$out/talking-head.png"

if [ -n "${DISPLAY:-}${WAYLAND_DISPLAY:-}" ] && [ "${WF_SKIP_BUILD:-0}" != 1 ]; then
  echo "== showing it in a window"
  gst-launch-1.0 wftestsrc is-live=true num-buffers="$frames" ! wfenc ! wfdec ! \
    wfrender hidden-lines=true ! videoconvert ! autovideosink
fi
