#!/bin/sh
# wfcodec --profile segment --bitrate: encode (the file decodes, every
# frame), bench (the 1 s window and segment figures in its JSON, the rate
# near the target, each frame within its segment's error), a ceiling
# honoured. Exit 0 pass, 1 fail, 77 skip.
set -u
. "$(dirname "$0")/toolcheck.sh"
need_tools wfcodec

"$wfcodec" encode --profile segment --bitrate 8 --frames 240 -o "$tmp/s.wfc" \
  2>"$tmp/enc.log" || fail "encode: $(cat "$tmp/enc.log")"
grep -q "240 frames in 8 segments" "$tmp/enc.log" || fail "encode: $(cat "$tmp/enc.log")"
"$wfcodec" decode "$tmp/s.wfc" -o "$tmp/s.pc2" 2>"$tmp/dec.log" || fail "decode"
grep -q "decoded 240 frames (0 concealed)" "$tmp/dec.log" || fail "decode: $(cat "$tmp/dec.log")"
"$wfcodec" bench --runs 1 --json --profile segment --bitrate 8 --frames 240 \
  >"$tmp/b.json" || fail "bench"
python3 - "$tmp/b.json" <<'PY' || fail "bench figures: $(cat "$tmp/b.json")"
import json, sys
j = json.load(open(sys.argv[1]))
b = j["bitrate"]
assert b["target_kbps"] == 8.0, b
assert b["windows"] == 240 - 2 * 30 + 1, b
assert b["segments"] == 7, b
assert abs(b["segment_mean_pct"] - 100.0) < 10.0, b
assert b["window_min_pct"] <= b["window_mean_pct"] <= b["window_max_pct"], b
# the bound of every frame, its segment's error (plus the output's rounding)
assert b["worst_error_over_target"] <= 1.01, b
PY
# a ceiling below what the target needs: the ceiling holds, the rate falls short
"$wfcodec" bench --runs 1 --json --profile segment --bitrate 8 --frames 240 \
  --max-error 0.00005 >"$tmp/c.json" || fail "bench with a ceiling"
python3 - "$tmp/c.json" <<'PY' || fail "ceiling: $(cat "$tmp/c.json")"
import json, sys
j = json.load(open(sys.argv[1]))
assert j["max_abs_error"] <= 0.00005 * 1.01, j
assert j["bitrate"]["segment_mean_pct"] > 110.0, j
PY
if "$wfcodec" bench --runs 1 --profile paper --bitrate 8 --frames 30 >/dev/null 2>&1; then
  fail "accepted --bitrate with the paper profile"
fi
[ $failures -eq 0 ] || exit 1
echo "segment rate tool: pass"
