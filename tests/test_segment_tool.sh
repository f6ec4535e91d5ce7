#!/bin/sh
# wfcodec --profile segment: encode, decode (the file's first record picks
# the segment decoder), bench, a damaged file concealed, bad options
# refused. Exit 0 pass, 1 fail, 77 skip.
set -u
. "$(dirname "$0")/toolcheck.sh"
need_tools wfcodec

"$wfcodec" encode --profile segment --segment 20 --frames 50 --max-error 0.001 \
  -o "$tmp/s.wfc" 2>"$tmp/enc.log" || fail "encode: $(cat "$tmp/enc.log")"
grep -q "50 frames in 3 segments" "$tmp/enc.log" || fail "encode: $(cat "$tmp/enc.log")"
"$wfcodec" decode "$tmp/s.wfc" -o "$tmp/s.pc2" 2>"$tmp/dec.log" || fail "decode"
grep -q "decoded 50 frames (0 concealed)" "$tmp/dec.log" || fail "decode: $(cat "$tmp/dec.log")"
# the bench's own decode measures the bound
"$wfcodec" bench --runs 1 --json --profile segment --segment 20 --frames 50 \
  --max-error 0.001 >"$tmp/b.json" || fail "bench"
python3 - "$tmp/b.json" <<'PY' || fail "bench figures: $(cat "$tmp/b.json")"
import json, sys
j = json.load(open(sys.argv[1]))
assert j["profile"] == "segment" and j["frames"] == 50 and j["basis_units"] == 3, j
assert 0 < j["max_abs_error"] <= 0.001 * 1.0001 and j["bpvf"] > 0, j
PY
# a damaged file: the bytes after the first segment's units zeroed out in
# the middle of a record are concealed, never fatal
size=$(wc -c <"$tmp/s.wfc")
cp "$tmp/s.wfc" "$tmp/d.wfc"
printf '\377\377\377\377\377\377\377\377' |
  dd of="$tmp/d.wfc" bs=1 seek=$((size * 2 / 3)) conv=notrunc 2>/dev/null
"$wfcodec" decode "$tmp/d.wfc" -o "$tmp/d.pc2" 2>"$tmp/dam.log"
rc=$?
# either a record length now runs past the end (an error naming the
# record) or a unit is refused and concealed
if [ $rc -eq 0 ]; then
  grep -q "concealed" "$tmp/dam.log" || fail "damaged file: $(cat "$tmp/dam.log")"
else
  grep -q "truncated frame record\|concealed" "$tmp/dam.log" ||
    fail "damaged file: $(cat "$tmp/dam.log")"
fi
for bad in "--segment 0" "--segment 257" "--components 65" "--bitrate 0.05"; do
  # shellcheck disable=SC2086
  if "$wfcodec" bench --runs 1 --profile segment $bad >/dev/null 2>&1; then
    fail "accepted $bad"
  fi
done
[ $failures -eq 0 ] || exit 1
echo "segment tool: pass"
