#!/usr/bin/env python3
"""Rate against error of the segment mode beside the low-delay profile.

For the built-in talking head and the shared standard sequences (when
present) it sweeps `--max-error` (multiples of the low-delay profile's
automatic error) for `--profile segment` and `--profile lowdelay` with
`wfcodec bench`, and prints bpvf (frames only, the model excluded) at
KG 0.5 / 0.2 / 0.1 / 0.05 / 0.02 %, interpolated as tools/bench_rd.py does
(log-log between the two nearest points), as a Markdown table.

    tools/bench_segment.py --wfcodec build/tools/wfcodec --data ../shared/data \\
        [--segment-args "--segment 30"] [--json seg.json]
"""
import argparse
import importlib.util
import json
import os
import shlex
import sys

_spec = importlib.util.spec_from_file_location(
    "bench_rd", os.path.join(os.path.dirname(os.path.abspath(__file__)), "bench_rd.py"))
bench_rd = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(bench_rd)

SCALES = [32, 16, 8, 4, 2, 1, 0.5, 0.25, 0.125]


def sweep(wfcodec, seq_args, coding, auto, log):
    pts = []
    for sc in SCALES:
        e = auto * sc
        j = bench_rd.bench(wfcodec, seq_args, coding + ["--max-error", "%.6g" % e])
        pts.append({"max_error": e, "bpvf": j["bpvf"], "kg_error": j["kg_error"]})
        log(f"  {coding[1]:9s} max-error {e:.3g}: {j['bpvf']:7.3f} bpvf, KG {j['kg_error']:.4f}")
        if j["kg_error"] < min(bench_rd.KG_TARGETS) / 2:
            break
    return pts


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--wfcodec", default="build/tools/wfcodec")
    ap.add_argument("--data", default="../shared/data")
    ap.add_argument("--segment-args", default="", help="more arguments for --profile segment")
    ap.add_argument("--json", help="write every point here")
    a = ap.parse_args()

    def log(msg):
        print(msg, file=sys.stderr, flush=True)

    inputs = [("talking-head", [])]
    for name in bench_rd.SEQUENCES:
        d = os.path.join(a.data, name)
        if os.path.isdir(d):
            inputs.append((name, ["--mesh", os.path.join(d, "mesh.obj"),
                                  "--animation", os.path.join(d, "anim.pc2")]))
    res = {}
    for name, seq_args in inputs:
        log(name)
        auto = bench_rd.bench(a.wfcodec, seq_args, ["--profile", "lowdelay"])["max_abs_error"]
        res[name] = {
            "segment": sweep(a.wfcodec, seq_args,
                             ["--profile", "segment"] + shlex.split(a.segment_args), auto, log),
            "lowdelay": sweep(a.wfcodec, seq_args, ["--profile", "lowdelay"], auto, log),
        }
    if a.json:
        with open(a.json, "w") as f:
            json.dump(res, f, indent=1)
    kgs = bench_rd.KG_TARGETS
    print("| sequence | profile | " + " | ".join(f"KG {k} %" for k in kgs) + " |")
    print("|---|---|" + "---:|" * len(kgs))
    for name, r in res.items():
        for prof in ("segment", "lowdelay"):
            vals = [bench_rd.interpolate(r[prof], k) for k in kgs]
            print(f"| {name} | {prof} | " +
                  " | ".join("-" if v is None else f"{v:.2f}" for v in vals) + " |")


if __name__ == "__main__":
    main()
