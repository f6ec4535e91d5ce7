#!/usr/bin/env bash
# Runs every command of the README's "Examples" block as written, in order,
# in a scratch directory holding the files they name (made from the talking
# head by the project's own elements). Only `build/` becomes the build
# directory. A command that plays to a window (autovideosink, playbin) or
# never ends runs for a few seconds and must get frames to the video sink;
# a sender or receiver that the next command talks to runs beside it; every
# other command must end by itself. Every one must post no error.
set -u
top="$WF_SOURCE_DIR"
build="$WF_BUILD_DIR"
tmp=$(mktemp -d)
bg=()
cleanup() {
  for p in "${bg[@]}"; do kill -9 "$p" 2>/dev/null; done
  rm -rf "$tmp"
}
trap cleanup EXIT
export GST_REGISTRY="$tmp/registry.bin"
export GST_PLUGIN_PATH="$build/gst"
unset DISPLAY WAYLAND_DISPLAY
# Without a display, Debian's DirectFB sink crashes the probe of
# autovideosink; ranked out, autovideosink falls back to its fake sink.
export GST_PLUGIN_FEATURE_RANK=dfbvideosink:0
fail=0 n=0
bad() { echo "FAILED: $*"; fail=1; }

# The files the examples name.
cd "$tmp" || exit 1
mkdir objs export
gst-launch-1.0 -q wftestsrc num-buffers=60 ! wfsink location=anim.pc2 &&
  gst-launch-1.0 -q wftestsrc num-buffers=1 ! wfsink location=objs/%04d.obj &&
  cp objs/0000.obj mesh.obj &&
  gst-launch-1.0 -q wftestsrc num-buffers=50 ! wfsink location=walk.gltf &&
  sed -i 's/"animations":\[{"name":"frames"/"animations":[{"name":"Run"/' walk.gltf &&
  grep -q '"name":"Run"' walk.gltf &&
  gst-launch-1.0 -q wftestsrc num-buffers=20 ! wfsink location=export/walk_%06d.obj ||
  { echo "could not make the examples' input files"; exit 1; }

# The commands: the first sh block after "Examples", continuation lines
# joined, comments dropped.
mapfile -t cmds < <(awk '
  /^Examples \(in a `meson devenv/ { want = 1; next }
  want && /^```sh/ { inblock = 1; next }
  inblock && /^```/ { exit }
  inblock {
    sub(/[ \t]+#.*$/, "")
    if ($0 ~ /^[ \t]*(#|$)/) next
    if (sub(/\\$/, "")) { line = line $0; next }
    print line $0; line = ""
  }' "$top/README.md")
[ "${#cmds[@]}" -ge 20 ] || { echo "found only ${#cmds[@]} commands in README.md"; exit 1; }

errors() { grep -E '^ERROR|CRITICAL|Segmentation fault' "$1"; }
video_frames() { grep -c 'gst_base_sink_chain_unlocked:<fake-video-sink> rendering object' "$1"; }

# Stops the commands running beside the last one (SIGINT: gst-launch -e ends
# the stream) and checks their logs.
stop_bg() {
  local i
  for i in "${!bg[@]}"; do
    kill -INT "${bg[$i]}" 2>/dev/null
    for _ in $(seq 100); do kill -0 "${bg[$i]}" 2>/dev/null || break; sleep 0.1; done
    kill -9 "${bg[$i]}" 2>/dev/null
    wait "${bg[$i]}" 2>/dev/null
    if errors "$tmp/bg$i.log"; then bad "beside: ${bgcmd[$i]}"; fi
  done
  bg=() bgcmd=()
}

bgcmd=()
for cmd in "${cmds[@]}"; do
  n=$((n + 1))
  cmd="${cmd//build\//$build/}"
  log="$tmp/cmd$n.log"
  echo "--- $cmd"
  if [ "${#bg[@]}" -eq 0 ] &&
    [[ "$cmd" =~ udpsrc|wfrtspserver || ("$cmd" =~ udpsink && ! "$cmd" =~ num-buffers) ]]; then
    # a server, receiver or endless sender: the next command is its peer
    bash -c "exec $cmd" >"$tmp/bg${#bg[@]}.log" 2>&1 &
    bg+=($!) bgcmd+=("$cmd")
    if [[ "$cmd" =~ wfrtspserver ]]; then
      for _ in $(seq 200); do (exec 3<>/dev/tcp/127.0.0.1/8554) 2>/dev/null && break; sleep 0.1; done
    else
      sleep 1
    fi
    continue
  fi
  if [[ "$cmd" =~ autovideosink|playbin || ! "$cmd" =~ num-buffers|filesrc|wfsrc|wfcodec ]]; then
    secs=6
    [[ "$cmd" =~ udpsrc|rtspsrc ]] && secs=10
    GST_DEBUG=basesink:6 GST_DEBUG_NO_COLOR=1 timeout -s INT $secs bash -c "exec $cmd" >"$log" 2>&1
    rc=$?
    frames=$(video_frames "$log")
    echo "    ran ${secs} s: $frames frame(s) at the video sink (rc $rc)"
    { [ "$rc" -eq 0 ] || [ "$rc" -eq 124 ]; } || bad "$cmd (exit $rc)"
    [ "$frames" -gt 0 ] || bad "$cmd: no frame reached the video sink"
  else
    timeout 300 bash -c "$cmd" >"$log" 2>&1
    rc=$?
    [ "$rc" -eq 0 ] || { tail -n 20 "$log"; bad "$cmd (exit $rc)"; }
  fi
  if errors "$log"; then bad "$cmd"; fi
  [ "${#bg[@]}" -eq 0 ] || stop_bg
done

# What the commands wrote.
for f in out.webm decoded.pc2 head.png head.wfc head.mdd walk.wfc segment.pc2 seg.wfc seg.mdd seg.pc2; do
  [ -s "$tmp/$f" ] || bad "$f was not written"
done
# The segment receiver got most of the 300 frames sent (PC2: the frame
# count at byte 28).
got=$(od -An -tu4 -j28 -N4 "$tmp/segment.pc2" 2>/dev/null | tr -d ' ')
echo "segment.pc2: ${got:-no} frames"
[ "${got:-0}" -ge 240 ] || bad "segment.pc2 holds ${got:-no} frames of the 300 sent"
echo "$n commands"
exit $fail
