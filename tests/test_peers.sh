#!/usr/bin/env bash
# tools/bench_rd.py with every profile and every peer on the first frames of
# horse-gallop (exit 77 without the shared data or a peer program, i.e. one
# of meshoptimizer, Draco, liblzma, Eigen): the tables and the JSON are
# well-formed, every KG value is finite and the sweeps reach the asked KG
# range, and two peers on the same grid agree (Draco --qp B --box sequence
# and grid+xz --bits B round to the same grid, so a wrong vertex order in
# the Draco peer would show as another error).
set -u
tools="$WF_BUILD_DIR/tools"
data="${WF_DATA_DIR:-}"
if [ -z "$data" ] || [ ! -f "$data/horse-gallop/anim.pc2" ]; then
  echo "shared data absent: skipped"
  exit 77
fi
for p in bench_peers bench_draco bench_xz bench_pca; do
  [ -x "$tools/$p" ] || { echo "$p not built (its library is absent): skipped"; exit 77; }
done
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
python3 "$WF_SOURCE_DIR/tools/bench_rd.py" --wfcodec "$tools/wfcodec" --data "$data" \
  --sequences horse-gallop --frames 6 --speed 1 --json "$tmp/rd.json" \
  >"$tmp/table.md" 2>"$tmp/log" || { echo "FAILED: bench_rd.py"; cat "$tmp/log"; exit 1; }
cat "$tmp/table.md"
seq=(--mesh "$data/horse-gallop/mesh.obj" --animation "$data/horse-gallop/anim.pc2" --frames 6)
kg() { sed -n 's/.*"kg_error": \([0-9.e+-]*\).*/\1/p'; }
for b in 9 11 13; do
  a=$("$tools/bench_draco" "${seq[@]}" --qp $b --box sequence | kg)
  x=$("$tools/bench_xz" "${seq[@]}" --bits $b | kg)
  echo "$b ${a:-none} ${x:-none}" >>"$tmp/same-grid"
done
cat "$tmp/same-grid"
python3 - "$tmp/rd.json" "$tmp/table.md" "$tmp/same-grid" <<'PY'
import json, math, re, sys
res = json.load(open(sys.argv[1]))["horse-gallop"]
table = open(sys.argv[2]).read().splitlines()
fail = []
methods = ["paper", "predictive", "lowdelay", "meshopt+zstd", "draco", "grid+xz", "pca+xz"]
for m in methods:
    pts = res.get(m, [])
    if len(pts) < 3:
        fail.append(f"{m}: {len(pts)} points")
    for p in pts:
        if not all(isinstance(p[k], (int, float)) and math.isfinite(p[k]) and p[k] >= 0
                   for k in ("bpvf", "kg_error", "max_abs_error")):
            fail.append(f"{m}: not a finite figure: {p}")
    kgs = [p["kg_error"] for p in pts if isinstance(p["kg_error"], (int, float))]
    # the sweeps span the table's range (KG 0.5 .. 0.02 %), or stop below it
    if kgs and not (min(kgs) <= 0.05 and max(kgs) >= 0.1):
        fail.append(f"{m}: KG {min(kgs):.4f} .. {max(kgs):.4f} misses 0.05 .. 0.1")
# the same grid, the same decoded coordinates, the same error
def kg_of(m, opts):
    for p in res[m]:
        if all(o in p["coding"] for o in opts) and p["coding"][:len(opts)] == opts:
            return p["kg_error"]
for b, a, x in (l.split() for l in open(sys.argv[3])):
    try:
        a, x = float(a), float(x)
    except ValueError:
        fail.append(f"{b} bits: no KG from Draco ({a}) or grid+xz ({x})")
        continue
    if not (x > 0 and abs(a - x) <= 1e-3 * x):
        fail.append(f"{b} bits: Draco --box sequence KG {a} against grid+xz KG {x}")
# the finer grid, the smaller error
kg = [kg_of("grid+xz", ["--bits", str(b), "--order", "1"]) for b in range(8, 18)]
kg = [k for k in kg if k is not None]
if len(kg) < 4 or any(k1 >= k0 for k0, k1 in zip(kg, kg[1:])):
    fail.append(f"grid+xz: KG not falling with the bits: {kg}")
# five tables of one row each, a number or "-" in every cell, KG 0.1 % filled
rows = [l for l in table if l.startswith("| horse-gallop |")]
heads = [l for l in table if l.startswith("| sequence |")]
if len(rows) != 5 or len(heads) != 5 or heads[0].split("|")[2:-1] != [f" {m} " for m in methods]:
    fail.append(f"tables: {len(heads)} heads, {len(rows)} rows: {heads[:1]}")
for i, r in enumerate(rows):
    for c in r.split("|")[2:-1]:
        c = c.strip()
        if c != "-" and not (math.isfinite(float(c)) and 0 < float(c) < 64):
            fail.append(f"table cell {c}")
        if i == 2 and c == "-":
            fail.append(f"no value at KG 0.1 %: {r}")
speed = [l for l in table if l.count("|") == 7 and re.match(r" --[a-z]", l.split("|")[2])]
if len(speed) != len(methods):
    fail.append(f"speed table: {len(speed)} rows")
for l in speed:
    enc, dec = float(l.split("|")[3]), float(l.split("|")[4])
    if not (enc > 0 and dec > 0):
        fail.append(f"speed row {l}")
for f in fail:
    print("FAILED:", f)
sys.exit(1 if fail else 0)
PY
