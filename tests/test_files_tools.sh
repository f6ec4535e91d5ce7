#!/bin/sh
# Files between the tools and the elements: wfcodec's .wfc and wfcmux's .wfc
# are read by both sides with the same frames, wfcodec writes MDD for .mdd
# and refuses other names, an OBJ sequence alone (no --mesh) is an input,
# --progress prints percent and time left, wfloss --plot draws its result
# and plot_results.py --netlab draws a wfnetlab table (experiment-loss.sh)
# (when /usr/bin/python3 has matplotlib). Exit 0 pass, 1 fail, 77 skip.
set -u
build=${WF_BUILD_DIR:-build}
wfcodec=$build/tools/wfcodec
wfloss=$build/tools/wfloss
if [ ! -x "$wfcodec" ] || [ ! -x "$wfloss" ] || ! command -v gst-launch-1.0 >/dev/null; then
  echo "wfcodec, wfloss or gst-launch-1.0 missing" >&2
  exit 77
fi
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
failures=0
fail() {
  echo "FAIL: $*" >&2
  failures=$((failures + 1))
}
launch() {
  gst-launch-1.0 -q "$@" >"$tmp/launch.log" 2>&1 || { cat "$tmp/launch.log" >&2; return 1; }
}

# wfcodec's file played by decodebin = wfcodec's own decode, byte for byte
"$wfcodec" encode --frames 45 --key-int 15 -o "$tmp/a.wfc" 2>/dev/null || fail "wfcodec encode"
"$wfcodec" decode "$tmp/a.wfc" -o "$tmp/a-tool.pc2" 2>/dev/null || fail "wfcodec decode"
launch filesrc location="$tmp/a.wfc" ! decodebin caps=application/x-wireframe ! \
  wfsink location="$tmp/a-gst.pc2" || fail "decodebin on wfcodec's file"
cmp -s "$tmp/a-tool.pc2" "$tmp/a-gst.pc2" || fail "decodebin and wfcodec decode differ"

# wfcmux's file decoded by wfcodec = the elements' own decode
launch wftestsrc num-buffers=40 ! wfenc key-int-max=10 ! wfcmux ! \
  filesink location="$tmp/b.wfc" || fail "recording"
launch wftestsrc num-buffers=40 ! wfenc key-int-max=10 ! wfdec ! \
  wfsink location="$tmp/b-gst.pc2" || fail "wfenc ! wfdec"
"$wfcodec" decode "$tmp/b.wfc" -o "$tmp/b-tool.pc2" 2>/dev/null || fail "wfcodec decode of wfcmux's file"
cmp -s "$tmp/b-tool.pc2" "$tmp/b-gst.pc2" || fail "wfcodec decode of wfcmux's file differs"

# MDD out, read back with the OBJ sequence's first file as the mesh
"$wfcodec" decode "$tmp/a.wfc" -o "$tmp/a.mdd" 2>/dev/null || fail "decode to .mdd"
"$wfcodec" decode "$tmp/a.wfc" --obj "$tmp/seq_%04d.obj" 2>/dev/null || fail "decode to OBJ"
out=$("$wfcodec" bench --runs 1 --mesh "$tmp/seq_0000.obj" --animation "$tmp/a.mdd" 2>&1)
echo "$out" | grep -q "45 frames .* at 30.00 fps" || fail "MDD read back: $out"
out=$("$wfcodec" bench --runs 1 --animation "$tmp/seq_%04d.obj" 2>&1)
echo "$out" | grep -q "45 frames" || fail "OBJ sequence without --mesh: $out"
# glTF out (the same writer as wfsink's), read back as mesh and animation
"$wfcodec" decode "$tmp/a.wfc" -o "$tmp/a.glb" 2>/dev/null || fail "decode to .glb"
out=$("$wfcodec" bench --runs 1 --animation "$tmp/a.glb" 2>&1)
echo "$out" | grep -q "45 frames .* at 30.00 fps" || fail "glTF read back: $out"
if "$wfcodec" decode "$tmp/a.wfc" -o "$tmp/a.xyz" 2>"$tmp/err"; then
  fail "decode to .xyz accepted"
fi
grep -q "\.mdd" "$tmp/err" || fail "refusal does not say what is written: $(cat "$tmp/err")"
[ ! -e "$tmp/a.xyz" ] || fail "decode to .xyz wrote a file"

# progress
"$wfcodec" encode --frames 30 --progress -o "$tmp/c.wfc" 2>"$tmp/err" || fail "encode --progress"
grep -q "encoding: 100%" "$tmp/err" || fail "no encoding progress: $(cat "$tmp/err")"
grep -q "left" "$tmp/err" || fail "no time left: $(cat "$tmp/err")"
"$wfcodec" encode --frames 30 -o "$tmp/c.wfc" 2>"$tmp/err"
grep -q "%" "$tmp/err" && fail "progress without --progress on a non-terminal"
"$wfloss" --frames 60 --rates 10 --seeds 2 --key-ints 0 --bursts 2 --progress \
  --jobs 1 >/dev/null 2>"$tmp/err" || fail "wfloss --progress"
grep -q "wfloss: 100%" "$tmp/err" || fail "no wfloss progress: $(cat "$tmp/err")"

# plot
if /usr/bin/python3 -c 'import matplotlib' 2>/dev/null; then
  "$wfloss" --frames 60 --rates 5,10 --seeds 2 --key-ints 0,15 --bursts 2 --jobs 1 \
    --plot "$tmp/loss.png" >/dev/null 2>"$tmp/err" || fail "wfloss --plot"
  [ -s "$tmp/loss.png" ] || fail "no plot: $(cat "$tmp/err")"
  # experiment-loss.sh's plot: wfnetlab table's output (table, then CSV)
  plot=${WF_SOURCE_DIR:-$(dirname "$0")/..}/tools/plot_results.py
  {
    echo "Mean PSNR (dB) ..."
    echo "loss%  I-int  plain  PLI  FEC  PLI+FEC"
    echo
    echo "loss_percent,key_int,pli,fec_percent,seed,mean_psnr_db,decoded,concealed,i_frames,error"
    for l in 0 10; do for k in never 8; do for v in "0,0" "1,0" "0,100" "1,100"; do
      for seed in 1 2; do echo "$l,$k,$v,$seed,$((60 - l - seed)).5,100,$l,3,"; done
    done; done; done
    echo "10,8,1,100,3,nan,0,0,0,failed"
  } >"$tmp/table.txt"
  /usr/bin/python3 "$plot" --netlab "$tmp/table.txt" --out "$tmp/table.png" 2>"$tmp/err" ||
    fail "plot_results.py --netlab: $(cat "$tmp/err")"
  [ -s "$tmp/table.png" ] || fail "no netlab plot"
  head -2 "$tmp/table.txt" >"$tmp/notable.txt"
  if /usr/bin/python3 "$plot" --netlab "$tmp/notable.txt" --out "$tmp/no.png" 2>"$tmp/err"; then
    fail "plot of a file without the CSV accepted"
  fi
  grep -q "no wfnetlab table CSV" "$tmp/err" || fail "refusal: $(cat "$tmp/err")"
else
  echo "no matplotlib for /usr/bin/python3: plot not checked" >&2
fi

[ "$failures" -eq 0 ] && echo "all checks passed"
[ "$failures" -eq 0 ]
