#!/usr/bin/env bash
# wfcodec bench on the shared standard sequences (exit 77 when they are
# absent) and on the built-in talking head: the JSON has every key, the
# figures are sane, and lowering the levels lowers the bits and the PSNR.
set -u
wfcodec="$WF_BUILD_DIR/tools/wfcodec"
fail=0
value() { sed -n "s/.*\"$2\": \([0-9.e+-]*\).*/\1/p" <<<"$1"; }
axis() { sed -n "s/.*\"$2\": {\"x\": \([0-9.]*\), \"y\": \([0-9.]*\), \"z\": \([0-9.]*\)}.*/\1 \2 \3/p" <<<"$1"; }
check() { if ! awk "BEGIN { exit !($2) }"; then echo "FAILED ($1): $2"; fail=1; fi; }

run() {
  local name=$1; shift
  local hi lo
  hi=$("$wfcodec" bench --json --runs 1 "$@") || { echo "FAILED: wfcodec bench $*"; fail=1; return; }
  lo=$("$wfcodec" bench --json --runs 1 --levels 32 "$@") || { fail=1; return; }
  echo "$name: $hi"
  for key in bpvf kbps psnr_db kg_error max_abs_error clipped encode_msamples_per_s decode_msamples_per_s; do
    [ -n "$(value "$hi" $key)" ] || { echo "FAILED ($name): no key $key"; fail=1; }
  done
  read -r x y z <<<"$(axis "$hi" bits_per_sample)"
  read -r lx ly lz <<<"$(axis "$lo" bits_per_sample)"
  check "$name" "$x > 0 && $y > 0 && $z > 0 && $x < 16 && $y < 16 && $z < 16"
  check "$name" "$lx < $x && $ly < $y && $lz < $z"
  check "$name" "$(value "$hi" psnr_db) > 45 && $(value "$lo" psnr_db) < $(value "$hi" psnr_db)"
  check "$name" "$(value "$hi" kbps) > $(value "$lo" kbps)"
  check "$name" "$(value "$hi" clipped) == 0"
  # 256 levels over the node range: the error stays below half a step of the
  # largest range, itself below twice the peak displacement.
  check "$name" "$(value "$hi" max_abs_error) <= 2 * $(value "$hi" peak) / 255 / 2 * 1.0001"
}

run talking-head
data="${WF_DATA_DIR:-}"
if [ -z "$data" ] || [ ! -d "$data/horse-gallop" ]; then
  echo "shared data absent: only the talking head was benchmarked"
  [ $fail -eq 0 ] && exit 77
  exit 1
fi
for seq in horse-gallop chickenCrossing pcow; do
  run "$seq" --mesh "$data/$seq/mesh.obj" --animation "$data/$seq/anim.pc2"
done
# chickenCrossing moves further than the fixed mode's automatic range: the
# clipping is counted and warned about, never silent.
errf=$(mktemp)
out=$("$wfcodec" bench --json --runs 1 --range-mode fixed --levels 1024 \
  --mesh "$data/chickenCrossing/mesh.obj" --animation "$data/chickenCrossing/anim.pc2" 2>"$errf")
err=$(cat "$errf"); rm -f "$errf"
check "chicken fixed" "$(value "$out" clipped) > 0"
grep -q "warning: .* clipped" <<<"$err" || { echo "FAILED: no clipping warning: $err"; fail=1; }
exit $fail
