#!/bin/sh
# tools/wfloss on short talking-head runs: PSNR at 0% loss is the lossless
# decode's (as wfcodec bench measures it), PSNR falls as a cumulative loss
# pattern grows, I-frames raise PSNR at 20% loss, the measured loss rates
# match the requested ones, the decode shortcut and the thread count do not
# change a single figure, and bad arguments are refused.
# Exit 0 pass, 1 fail, 77 skip.
set -u
. "$(dirname "$0")/toolcheck.sh"
need_tools wfloss wfcodec

frames=200

# 1. 0% loss = the lossless decode.
"$wfcodec" bench --frames $frames --runs 1 --json > "$tmp/bench.json" || fail "wfcodec bench"
lossless=$(sed -n 's/.*"psnr_db": \([0-9.]*\).*/\1/p' "$tmp/bench.json")
"$wfloss" --frames $frames --rates 0 --key-ints 0 --bursts 2 --seeds 2 --jobs 1 --csv \
  > "$tmp/zero.csv" || fail "wfloss at 0%"
for v in $(column "$tmp/zero.csv" psnr_all_mean); do
  awk -v a="$v" -v b="$lossless" 'BEGIN { d = a - b; exit !(b > 30 && d < 1e-4 && d > -1e-4) }' ||
    fail "PSNR at 0% loss $v != lossless decode $lossless"
done
[ -n "$lossless" ] || fail "no PSNR from wfcodec bench"

# 2. Cumulative patterns with I-frames (every 15 and 8): every added loss
#    lowers the PSNR (mean of 3 seeds), for the whole model and for Skin and
#    Teeth, with either concealment. Without I-frames the drift never heals
#    and its size wanders (lost residuals of an opening and a closing mouth
#    cancel), so there only a steep fall below the lossless figure is asked.
"$wfloss" --frames $frames --rates 0,10,20,30 --patterns cumulative --key-ints 0,15,8 \
  --concealment repeat,extrapolate --bursts 2 --seeds 3 --jobs 1 --csv > "$tmp/cum.csv" || fail "wfloss cumulative"
for conceal in repeat extrapolate; do
  for col in psnr_all_mean Skin_mean Teeth_mean; do
    for k in 15 8; do
      column "$tmp/cum.csv" $col "c[\"concealment\"] == \"$conceal\" && c[\"key_int\"] == $k" > "$tmp/series"
      [ "$(wc -l < "$tmp/series")" -eq 4 ] || fail "$conceal $col: expected 4 rates"
      awk 'NR > 1 && !($1 < prev - 0.5) { bad = 1 } { prev = $1 } END { exit bad }' "$tmp/series" ||
        fail "$conceal key-int $k $col does not fall with the loss rate: $(tr '\n' ' ' < "$tmp/series")"
    done
    column "$tmp/cum.csv" $col "c[\"concealment\"] == \"$conceal\" && c[\"key_int\"] == 0" > "$tmp/series"
    awk 'NR == 1 { top = $1 } NR > 1 && !($1 < top - 20) { bad = 1 } END { exit bad || NR != 4 }' "$tmp/series" ||
      fail "$conceal key-int 0 $col: no steep fall with loss: $(tr '\n' ' ' < "$tmp/series")"
  done
done
# The cumulative patterns hit the rate exactly: round(L * 199) of 199 frames.
for r in 10 20 30; do
  cond="c[\"rate\"] == $r && c[\"concealment\"] == \"repeat\" && c[\"key_int\"] == 0"
  got=$(column "$tmp/cum.csv" loss_mean "$cond")
  sd=$(column "$tmp/cum.csv" loss_sd "$cond")
  awk -v g="$got" -v s="$sd" -v r="$r" -v m=$((frames - 1)) \
    'BEGIN { want = 100 * int(r / 100 * m + 0.5) / m; d = g - want; exit !(d < 1e-3 && d > -1e-3 && s == 0) }' ||
    fail "cumulative loss at $r%: measured $got% (sd $sd)"
done

# 2b. Long extrapolated bursts push errors past R: PSNR below 0 dB is still a
#     PSNR (every node of the talking head moves, so none may be left empty).
"$wfloss" --rates 30 --patterns cumulative --concealment extrapolate --key-ints 0 \
  --bursts 3 --seeds 3 --jobs 1 --csv > "$tmp/neg.csv" || fail "wfloss extrapolate 30%"
lowest=$(column "$tmp/neg.csv" psnr_all_min)
awk -v v="$lowest" 'BEGIN { exit !(v < 0) }' || fail "expected a run below 0 dB here, got $lowest"
for node in Skin Teeth UpperLip LowerLip EyeCorner EyeLash EyeBrow Nostril; do
  v=$(column "$tmp/neg.csv" ${node}_mean)
  [ -n "$v" ] || fail "no PSNR for $node at 30% extrapolated loss"
done

# 3. At 20% loss, I-frames every 8 frames beat none, node by node.
"$wfloss" --frames $frames --rates 20 --key-ints 0,8 --bursts 2,4 --seeds 3 --jobs 1 --csv \
  > "$tmp/key.csv" || fail "wfloss I-frames"
for col in psnr_all_mean Skin_mean Teeth_mean; do
  for pat in cumulative noncumulative; do
    for b in 2 4; do
      cond="c[\"pattern\"] == \"$pat\" && c[\"burst\"] == $b && c[\"concealment\"] == \"repeat\""
      none=$(column "$tmp/key.csv" $col "$cond && c[\"key_int\"] == 0")
      eight=$(column "$tmp/key.csv" $col "$cond && c[\"key_int\"] == 8")
      awk -v a="$eight" -v b="$none" 'BEGIN { exit !(a > b + 3) }' ||
        fail "$col $pat b=$b at 20%: I every 8 gives $eight dB, none $none dB"
    done
  done
done

# 4. Non-cumulative Gilbert patterns: the mean measured rate over 40 seeds is
#    within 4 standard errors of the request. For a 2-state chain with
#    r = 1/b and p = L r / (1 - L), the loss fraction over m frames has a
#    variance of about L (1 - L) / m * (1 + rho) / (1 - rho), rho = 1 - p - r.
"$wfloss" --rates 5,20,30 --patterns noncumulative --concealment repeat --key-ints 0 \
  --bursts 3 --seeds 40 --csv > "$tmp/gil.csv" || fail "wfloss non-cumulative"
for r in 5 20 30; do
  got=$(column "$tmp/gil.csv" loss_mean "c[\"rate\"] == $r")
  awk -v g="$got" -v r="$r" 'BEGIN {
      L = r / 100; b = 3; m = 763; rr = 1 / b; p = L * rr / (1 - L); rho = 1 - p - rr
      se = 100 * sqrt(L * (1 - L) / m * (1 + rho) / (1 - rho) / 40)
      d = g - r; if (d < 0) d = -d
      if (d > 4 * se) { printf "tolerance %.3f%%\n", 4 * se; exit 1 } }' ||
    fail "non-cumulative loss at $r%: measured $got%"
done

# 5. The shortcut and the threads change nothing, to the last printed digit.
args="--frames $frames --rates 0,8,16,24 --key-ints 0,15,8 --bursts 2 --seeds 2 --csv
  --concealment repeat,extrapolate"
"$wfloss" $args --jobs 2 > "$tmp/fast.csv" || fail "wfloss --jobs 2"
"$wfloss" $args --jobs 1 --no-shortcut > "$tmp/plain.csv" || fail "wfloss --no-shortcut"
cmp -s "$tmp/fast.csv" "$tmp/plain.csv" || fail "--no-shortcut --jobs 1 differs from the default"

# 6. Table 2: more I-frames, more bits; JSON is one object.
"$wfloss" --frames $frames --table2 --csv > "$tmp/t2.csv" || fail "wfloss --table2"
awk -F, 'NR > 1 { k[NR] = $1; v[NR] = $2 } END {
    exit !(NR == 5 && k[2] == 0 && v[3] > v[2] && v[4] > v[3] && v[5] > v[4]) }' "$tmp/t2.csv" ||
  fail "Table 2 bitrates do not grow with the I-frame rate: $(tr '\n' ' ' < "$tmp/t2.csv")"
"$wfloss" --frames 60 --rates 0,10 --key-ints 0 --bursts 2 --seeds 1 \
  --concealment extrapolate,repeat --json > "$tmp/out.json" ||
  fail "wfloss --json"
if command -v python3 > /dev/null; then
  python3 -c 'import json,sys; d=json.load(open(sys.argv[1])); assert len(d["loss"]) == 8 and d["nodes"][0] == "Skin"' \
    "$tmp/out.json" || fail "JSON output does not parse or is incomplete"
fi

# 7. Bad arguments and files are refused with a message, not a crash.
expect_refused() {
  want=$1; shift
  "$wfloss" "$@" > /dev/null 2> "$tmp/err"
  rc=$?
  [ $rc -eq "$want" ] && [ -s "$tmp/err" ] || fail "wfloss $* exited $rc (wanted $want with a message)"
}
expect_refused 2 --rates 10,5
expect_refused 2 --rates 70 --bursts 2
expect_refused 2 --bogus
expect_refused 2 --seeds 0
expect_refused 2 --concealment repeat,repeat
expect_refused 2 --csv --json
expect_refused 1 --mesh "$tmp/missing.obj" --animation "$tmp/missing.pc2"
expect_refused 1 --nodes NoSuchNode --frames 20 --rates 0 --seeds 1 --key-ints 0 --bursts 2
expect_refused 1 --frames 1

[ $failures -eq 0 ] || { echo "$failures check(s) failed" >&2; exit 1; }
echo "wfloss: all checks passed"
exit 0
