#!/usr/bin/env bash
# Renders an animated wireframe to a WebM video through the whole codec:
#   wfsrc (or wftestsrc) ! wfenc ! wfdec ! wfrender ! vp8enc ! webmmux ! filesink
# then checks that the file plays back (demux + VP8 decode of every frame)
# and prints where it is, its duration and its frame count.
#
#   pipelines/render-file.sh [options] [MESH ANIMATION]
#     -o FILE     output WebM (default: ./out/<name>.webm)
#     -n FRAMES   frames to render; the animation loops (default: 240 for a
#                 file, 764 for the talking head)
#     -s WxH      picture size (default 640x480)
#     -p PNG      instead of a video, write frame number -f as a PNG
#     -f FRAME    the frame for -p (default 0)
#     -r "PROPS"  wfrender properties, e.g. -r "azimuth=90 elevation=15"
#
# Without MESH and ANIMATION it takes horse-gallop from ../shared/data (or
# $WF_DATA_DIR) when present, else the talking head of wftestsrc. The plugin
# comes from $WF_BUILD_DIR/gst (default: <repo>/build/gst).
set -eu

top=$(cd "$(dirname "$0")/.." && pwd)
build="${WF_BUILD_DIR:-$top/build}"
out=""
frames=""
size="640x480"
png=""
snap_frame=0
props=""

usage() {
  sed -n '2,19p' "$0" | sed 's/^# \{0,1\}//' >&2
  exit 2
}

while getopts "o:n:s:p:f:r:h" opt; do
  case "$opt" in
    o) out="$OPTARG" ;;
    n) frames="$OPTARG" ;;
    s) size="$OPTARG" ;;
    p) png="$OPTARG" ;;
    f) snap_frame="$OPTARG" ;;
    r) props="$OPTARG" ;;
    *) usage ;;
  esac
done
shift $((OPTIND - 1))

case "$size" in
  [0-9]*x[0-9]*) width=${size%x*}; height=${size#*x} ;;
  *) echo "render-file.sh: bad size '$size' (want WxH)" >&2; exit 2 ;;
esac
case "$snap_frame$frames" in
  *[!0-9]*) echo "render-file.sh: -n and -f take frame numbers" >&2; exit 2 ;;
esac

if [ ! -f "$build/gst/libgstwireframe.so" ]; then
  echo "render-file.sh: no plugin in $build/gst; build first:" >&2
  echo "  meson setup $build $top && ninja -C $build" >&2
  exit 1
fi
export GST_PLUGIN_PATH="$build/gst${GST_PLUGIN_PATH:+:$GST_PLUGIN_PATH}"
export GST_REGISTRY="${GST_REGISTRY:-$build/render-file-registry.bin}"
if ! gst-inspect-1.0 wfrender >/dev/null 2>&1; then
  echo "render-file.sh: the wireframe plugin in $build/gst does not load:" >&2
  gst-inspect-1.0 wfrender >&2 || true
  exit 1
fi

data="${WF_DATA_DIR:-$top/../shared/data}"
if [ $# -ge 2 ]; then
  mesh="$1"
  anim="$2"
elif [ $# -eq 1 ]; then
  usage
elif [ -f "$data/horse-gallop/mesh.obj" ] && [ -f "$data/horse-gallop/anim.pc2" ]; then
  mesh="$data/horse-gallop/mesh.obj"
  anim="$data/horse-gallop/anim.pc2"
  # The horse walks along z: look at it from the side.
  props="${props:-azimuth=90 elevation=12 auto-rotate=15}"
else
  mesh=""
  anim=""
fi

# Quote file names for gst-launch (spaces, quotes).
q() { printf '"%s"' "$(printf '%s' "$1" | sed 's/["\\]/\\&/g')"; }

if [ -n "$mesh" ]; then
  for f in "$mesh" "$anim"; do
    [ -r "$f" ] || { echo "render-file.sh: cannot read $f" >&2; exit 1; }
  done
  name=$(basename "$(dirname "$mesh")")
  [ "$name" = "." ] && name=$(basename "${mesh%.*}")
  frames="${frames:-240}"
  src="wfsrc mesh-location=$(q "$mesh") animation-location=$(q "$anim") loop=true"
else
  name="talking-head"
  frames="${frames:-764}"
  src="wftestsrc"
fi

render="wfrender $props ! video/x-raw,width=$width,height=$height"

if [ -n "$png" ]; then
  mkdir -p "$(dirname "$png")"
  tmp=$(mktemp -d)
  trap 'rm -rf "$tmp"' EXIT
  # multifilesink keeps only the last picture: frame snap_frame.
  eval gst-launch-1.0 -q "$src" num-buffers=$((snap_frame + 1)) ! wfenc ! wfdec ! \
    "$render" ! videoconvert ! pngenc ! \
    multifilesink max-files=1 location="$(q "$tmp/%06d.png")"
  shot=$(printf '%s/%06d.png' "$tmp" "$snap_frame")
  [ -s "$shot" ] || { echo "render-file.sh: no picture was made" >&2; exit 1; }
  mv "$shot" "$png"
  echo "$png: frame $snap_frame of $name, ${width}x${height}"
  exit 0
fi

out="${out:-$top/out/$name.webm}"
mkdir -p "$(dirname "$out")"
echo "rendering $frames frames of $name to $out"
eval gst-launch-1.0 -q "$src" num-buffers="$frames" ! wfenc ! wfdec ! \
  "$render" ! videoconvert ! vp8enc deadline=1 target-bitrate=2000000 ! webmmux ! \
  filesink location="$(q "$out")"

# Check that it plays: demux and decode every frame, count them.
log=$(gst-launch-1.0 -v filesrc location="$out" ! matroskademux ! vp8dec ! \
  fakesink silent=false 2>&1 | grep 'fakesink0.*chain' || true)
decoded=$(printf '%s\n' "$log" | grep -c chain || true)
if command -v gst-discoverer-1.0 >/dev/null 2>&1; then
  duration=$(gst-discoverer-1.0 "$out" 2>/dev/null | sed -n 's/^ *Duration: //p' | head -n 1)
else
  # The last decoded picture's pts (gst-discoverer-1.0 is in
  # gstreamer1.0-plugins-base-apps).
  duration="last pts $(printf '%s\n' "$log" | tail -n 1 | sed -n 's/.*pts: \([0-9:.]*\).*/\1/p')"
fi
if [ "$decoded" -ne "$frames" ]; then
  echo "render-file.sh: $out decodes to $decoded frames, expected $frames" >&2
  exit 1
fi
echo "$out: $decoded frames decoded back, ${width}x${height}, duration ${duration:-unknown}"
