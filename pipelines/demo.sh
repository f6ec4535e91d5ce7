#!/usr/bin/env bash
# The main job on the built-in talking head, no files needed:
# installs what is missing, builds, codes and decodes the talking head
# (wftestsrc ! wfenc ! wfdec ! wfcompare), renders it to a WebM video and a
# PNG snapshot, and prints the coding figures. With a display it also opens a
# window.
#   pipelines/demo.sh [OUTDIR]      (default: ./out)
set -eu
top=$(cd "$(dirname "$0")/.." && pwd)
. "$top/tests/deps.sh"
wf_install_deps
build="${WF_BUILD_DIR:-$top/build}"
[ -f "$build/build.ninja" ] || meson setup "$build" "$top" >/dev/null
ninja -C "$build" >/dev/null
out="${1:-$top/out}"
mkdir -p "$out"

echo "== wfcodec bench: the talking head, 764 frames, 256 levels, I-frame only first"
"$build/tools/wfcodec" bench

export GST_PLUGIN_PATH="$build/gst${GST_PLUGIN_PATH:+:$GST_PLUGIN_PATH}"
export GST_REGISTRY="$build/demo-registry.bin"
if gst-inspect-1.0 wfrender >/dev/null 2>&1; then
  echo "== wftestsrc ! wfenc ! wfdec ! wfrender -> $out/talking-head.webm"
  gst-launch-1.0 -q wftestsrc num-buffers=764 ! wfenc ! wfdec ! wfrender ! \
    videoconvert ! vp8enc deadline=1 ! webmmux ! filesink location="$out/talking-head.webm"
  echo "== snapshot of frame 100 -> $out/talking-head.png"
  snap=$(mktemp -d)
  gst-launch-1.0 -q wftestsrc num-buffers=101 ! wfenc ! wfdec ! wfrender ! videoconvert ! \
    pngenc ! multifilesink location="$snap/%03d.png"
  mv "$snap/100.png" "$out/talking-head.png"
  rm -rf "$snap"
  ls -l "$out/talking-head.webm" "$out/talking-head.png" 2>/dev/null || true
  if [ -n "${DISPLAY:-}${WAYLAND_DISPLAY:-}" ]; then
    gst-launch-1.0 wftestsrc is-live=true num-buffers=764 ! wfenc ! wfdec ! wfrender ! \
      videoconvert ! autovideosink
  fi
else
  echo "(the wfrender element is not built yet: no video made)"
fi
