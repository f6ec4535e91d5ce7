#!/usr/bin/env bash
# bench_pca --window (docs/segment-mode.md "Where chickenCrossing's bytes
# go"): a window as long as the sequence or longer codes exactly what the
# whole-sequence baseline codes; shorter windows are reassembled in order
# (all their components at a fine step: the error stays that of the whole
# sequence's); a negative window is refused. Exit 77 without the shared
# data or bench_pca (Eigen, liblzma).
set -u
pca="$WF_BUILD_DIR/tools/bench_pca"
data="${WF_DATA_DIR:-}"
if [ -z "$data" ] || [ ! -f "$data/horse-gallop/anim.pc2" ]; then
  echo "shared data absent: skipped"
  exit 77
fi
[ -x "$pca" ] || { echo "bench_pca not built (Eigen or liblzma absent): skipped"; exit 77; }
seq=(--mesh "$data/horse-gallop/mesh.obj" --animation "$data/horse-gallop/anim.pc2" --frames 12
  --k 64 --bits 16)
whole=$("$pca" "${seq[@]}") || { echo "FAILED: bench_pca"; exit 1; }
same=$("$pca" "${seq[@]}" --window 12) || { echo "FAILED: --window 12"; exit 1; }
longer=$("$pca" "${seq[@]}" --window 100) || { echo "FAILED: --window 100"; exit 1; }
win=$("$pca" "${seq[@]}" --window 5) || { echo "FAILED: --window 5"; exit 1; }
if "$pca" "${seq[@]}" --window -1 >/dev/null 2>&1; then
  echo "FAILED: --window -1 accepted"
  exit 1
fi
printf '%s\n' "$whole" "$win"
python3 - "$whole" "$same" "$longer" "$win" <<'PY'
import json, sys
w, s, l, x = (json.loads(a) for a in sys.argv[1:])
fail = []
for name, o in (("--window 12", s), ("--window 100", l)):
    for k in ("bytes", "kg_error", "max_abs_error", "params"):
        if o[k] != w[k]:
            fail.append(f"{name}: {k} {o[k]} against {w[k]}")
if x["params"].get("window") != 5:
    fail.append(f"--window 5: params {x['params']}")
# 12 frames of horse-gallop in windows of 5, 5, 2, every component kept at
# 16 bits: each window codes its frames as finely as the whole sequence is
# coded, so a window put at the wrong frames would show as a large error
if not (0 < x["kg_error"] <= 2 * w["kg_error"]) or not x["max_abs_error"] <= 2 * w["max_abs_error"]:
    fail.append(f"--window 5: KG {x['kg_error']}, max {x['max_abs_error']} against "
                f"{w['kg_error']}, {w['max_abs_error']}")
if not x["bytes"] > 0:
    fail.append(f"--window 5: {x['bytes']} bytes")
print("\n".join(fail) or "ok")
sys.exit(1 if fail else 0)
PY
