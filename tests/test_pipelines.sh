#!/usr/bin/env bash
# Runs the real scripts of pipelines/ headless on short inputs and checks what
# they produce. Usage: test_pipelines.sh demo|render|equal
set -u
top="$WF_SOURCE_DIR"
build="$WF_BUILD_DIR"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
export GST_REGISTRY="$tmp/registry.bin"
export GST_PLUGIN_PATH="$build/gst"
unset DISPLAY WAYLAND_DISPLAY
fail=0
check() { if ! eval "$1"; then echo "FAILED: $1"; fail=1; fi; }

case "${1:-}" in
  demo)
    WF_SKIP_BUILD=1 WF_DEMO_FRAMES=60 WF_BUILD_DIR="$build" "$top/pipelines/demo.sh" "$tmp/out" >"$tmp/log" 2>&1
    rc=$?
    cat "$tmp/log"
    check "[ $rc -eq 0 ]"
    check "[ -s '$tmp/out/talking-head.webm' ]"
    check "[ -s '$tmp/out/talking-head.png' ]"
    # The PNG is a real 640x480 picture.
    check "head -c 24 '$tmp/out/talking-head.png' | od -An -tx1 | tr -d ' \n' | grep -q '^89504e470d0a1a0a0000000d4948445200000280000001e0'"
    # The GStreamer round trip printed a mean PSNR above 40 dB.
    psnr=$(sed -n 's/.*mean-psnr=(double)\([0-9.]*\).*/\1/p' "$tmp/log" | head -1)
    check "[ -n '$psnr' ] && awk 'BEGIN { exit !($psnr > 40) }'"
    # The video decodes back to the 60 frames.
    n=$(gst-launch-1.0 -v filesrc location="$tmp/out/talking-head.webm" ! matroskademux ! vp8dec ! \
        fakesink silent=false -v 2>/dev/null | grep -c 'last-message = chain')
    check "[ '$n' -eq 60 ]"
    ;;
  render)
    WF_BUILD_DIR="$build" "$top/pipelines/render-file.sh" -n 30 -o "$tmp/r.webm" >"$tmp/log" 2>&1
    rc=$?
    cat "$tmp/log"
    check "[ $rc -eq 0 ]"
    check "[ -s '$tmp/r.webm' ]"
    WF_BUILD_DIR="$build" "$top/pipelines/render-file.sh" -p "$tmp/f.png" -f 5 >>"$tmp/log" 2>&1
    check "[ -s '$tmp/f.png' ]"
    ;;
  equal)
    # The GStreamer round trip gives exactly the bytes and the PSNR that
    # wfcodec bench reports for the same input and range mode.
    json=$("$build/tools/wfcodec" bench --range-mode adaptive --frames 120 --runs 1 --json)
    bytes=$(echo "$json" | sed -n 's/.*"bytes": \([0-9]*\).*/\1/p')
    psnr=$(echo "$json" | sed -n 's/.*"psnr_db": \([0-9.]*\).*/\1/p')
    gst-launch-1.0 -m wftestsrc num-buffers=120 ! tee name=t ! queue ! c.sink_ref \
      t. ! queue ! wfenc ! tee name=e ! queue ! wfdec ! c.sink \
      wfcompare name=c post-messages=false ! fakesink \
      e. ! queue ! filesink location="$tmp/coded.bin" >"$tmp/log" 2>&1
    check "[ $? -eq 0 ]"
    gpsnr=$(sed -n 's/.*mean-psnr=(double)\([0-9.]*\).*/\1/p' "$tmp/log" | head -1)
    gbytes=$(stat -c %s "$tmp/coded.bin")
    echo "wfcodec bench: $bytes bytes, PSNR $psnr dB; gst-launch: $gbytes bytes, PSNR $gpsnr dB"
    check "[ -n '$bytes' ] && [ '$bytes' = '$gbytes' ]"
    check "[ -n '$gpsnr' ] && awk 'BEGIN { d = $psnr - $gpsnr; exit !(d < 1e-3 && d > -1e-3) }'"
    ;;
  *) echo "usage: $0 demo|render|equal"; exit 2 ;;
esac
exit $fail
