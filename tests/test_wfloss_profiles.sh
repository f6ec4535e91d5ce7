#!/bin/sh
# tools/wfloss --profile P for the four profiles on short talking-head runs:
# at 0% loss the mean PSNR is the lossless decode's (wfcodec bench --profile
# P on the same frames, also with --max-error), the PSNR falls as a
# cumulative loss pattern grows when there are I-frames (key units), the
# decode shortcut and the thread count change no figure, CSV and JSON are
# well-formed and name the profile, and options that do not fit a profile
# are refused. Without --profile the output is the paper profile's.
# Exit 0 pass, 1 fail, 77 skip.
set -u
. "$(dirname "$0")/toolcheck.sh"
need_tools wfloss wfcodec

frames=120

# $1 profile, then extra coding options for both tools.
check_zero() {
  p=$1
  shift
  "$wfcodec" bench --profile "$p" --frames $frames --runs 1 --json "$@" > "$tmp/bench.json" ||
    fail "wfcodec bench --profile $p $*"
  lossless=$(sed -n 's/.*"psnr_db": \([0-9.]*\).*/\1/p' "$tmp/bench.json")
  [ -n "$lossless" ] || fail "no PSNR from wfcodec bench --profile $p $*"
  "$wfloss" --profile "$p" --frames $frames --rates 0 --key-ints 0 --bursts 2 --seeds 2 \
    --jobs 1 --csv "$@" > "$tmp/zero.csv" || fail "wfloss --profile $p $* at 0%"
  v=$(column "$tmp/zero.csv" psnr_all_mean)
  [ "$(echo "$v" | wc -l)" -eq 2 ] || fail "$p: expected 2 rows (both pattern kinds), got: $v"
  for x in $v; do
    awk -v a="$x" -v b="$lossless" 'BEGIN { d = a - b; exit !(b > 30 && d < 1e-4 && d > -1e-4) }' ||
      fail "$p $*: PSNR at 0% loss $x != lossless decode $lossless"
  done
}
check_zero paper
check_zero predictive
check_zero lowdelay
check_zero lowdelay --max-error 0.002
check_zero segment
check_zero segment --max-error 0.002 --segment 20

# The option reaches the coder: four profiles, four streams (paper and
# predictive decode to the same frames, so their bitrates tell them apart).
for p in paper predictive lowdelay segment; do
  "$wfloss" --profile $p --frames $frames --key-ints 0 --table2 --csv > "$tmp/z-$p.csv" ||
    fail "wfloss --profile $p --table2"
  column "$tmp/z-$p.csv" bytes
done | sort -u | wc -l > "$tmp/distinct"
[ "$(cat "$tmp/distinct")" -eq 4 ] || fail "the four profiles do not give four stream sizes"

# Without --profile: the paper profile, to the byte.
"$wfloss" --frames 60 --rates 0,10 --key-ints 0,15 --bursts 2 --seeds 1 --jobs 1 --csv \
  > "$tmp/default.csv" || fail "wfloss default"
"$wfloss" --profile paper --frames 60 --rates 0,10 --key-ints 0,15 --bursts 2 --seeds 1 \
  --jobs 1 --csv > "$tmp/paper.csv" || fail "wfloss --profile paper"
cmp -s "$tmp/default.csv" "$tmp/paper.csv" || fail "--profile paper differs from the default"

# Cumulative patterns with I-frames (key units): every added loss lowers the
# PSNR of the model (mean of 3 seeds) by more than 0.5 dB; the shortcut and
# the threads change nothing.
for p in paper predictive lowdelay segment; do
  case $p in
    segment) keys="--segment 15 --key-ints 15,30" ;;
    *) keys="--key-ints 15,8" ;;
  esac
  args="--profile $p --frames $frames --rates 0,10,20,30 --patterns cumulative --bursts 2
    --seeds 3 --concealment repeat,extrapolate --csv $keys"
  "$wfloss" $args --jobs 2 > "$tmp/cum.csv" || fail "wfloss $p cumulative"
  "$wfloss" $args --jobs 1 --no-shortcut > "$tmp/plain.csv" || fail "wfloss $p --no-shortcut"
  cmp -s "$tmp/cum.csv" "$tmp/plain.csv" || fail "$p: --no-shortcut --jobs 1 differs"
  [ "$(wc -l < "$tmp/cum.csv")" -eq 17 ] || fail "$p: expected 16 rows and a header"
  for conceal in repeat extrapolate; do
    for k in $(echo "$keys" | sed 's/.*--key-ints //; s/,/ /g'); do
      column "$tmp/cum.csv" psnr_all_mean \
        "c[\"concealment\"] == \"$conceal\" && c[\"key_int\"] == $k" > "$tmp/series"
      awk 'NR > 1 && !($1 < prev - 0.5) { bad = 1 } { prev = $1 } END { exit bad || NR != 4 }' \
        "$tmp/series" ||
        fail "$p $conceal key-int $k: PSNR does not fall with loss: $(tr '\n' ' ' < "$tmp/series")"
    done
  done
  # every row complete: a number in every PSNR and loss column
  awk -F, 'NR > 1 && ($6 == "" || $10 == "" || $11 == "" || $10 !~ /^-?[0-9.]+$/) { bad = 1 }
    END { exit bad }' "$tmp/cum.csv" || fail "$p: an empty or malformed CSV field"
done

# JSON: one object naming the profile; Table 2 as CSV with a row per key-int.
if command -v python3 > /dev/null; then
  for p in predictive lowdelay segment; do
    "$wfloss" --profile $p --frames 60 --rates 0,10 --key-ints 0,30 --bursts 2 --seeds 1 \
      --json > "$tmp/out.json" || fail "wfloss --profile $p --json"
    python3 -c 'import json,sys
d = json.load(open(sys.argv[1]))
assert d["profile"] == sys.argv[2], d.get("profile")
assert len(d["loss"]) == 8 and len(d["table2"]) == 2
assert all(r["kbps"] > 0 for r in d["table2"])' "$tmp/out.json" $p ||
      fail "$p: JSON output does not parse or is incomplete"
  done
fi
for p in predictive lowdelay segment; do
  "$wfloss" --profile $p --frames 60 --key-ints 0,30 --table2 --csv > "$tmp/t2.csv" ||
    fail "wfloss --profile $p --table2"
  awk -F, 'NR > 1 && $2 > 0 { n++ } END { exit !(NR == 3 && n == 2) }' "$tmp/t2.csv" ||
    fail "$p: Table 2 CSV: $(tr '\n' ' ' < "$tmp/t2.csv")"
done

# Options that do not fit the profile are refused with a message.
expect_refused() {
  "$wfloss" "$@" --frames 30 --rates 0 --seeds 1 > /dev/null 2> "$tmp/err"
  rc=$?
  [ $rc -eq 2 ] && [ -s "$tmp/err" ] || fail "wfloss $* exited $rc (wanted 2 with a message)"
}
expect_refused --profile bogus
expect_refused --max-error 0.001
expect_refused --profile predictive --max-error 0.001
expect_refused --profile lowdelay --max-error -1
expect_refused --profile lowdelay --levels 64
expect_refused --segment 15
expect_refused --profile segment --key-ints 0,15
expect_refused --profile segment --segment 0
expect_refused --profile segment --components 65

[ $failures -eq 0 ] || { echo "$failures check(s) failed" >&2; exit 1; }
echo "wfloss profiles: all checks passed"
exit 0
