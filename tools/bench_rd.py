#!/usr/bin/env python3
"""Rate-distortion sweep of the codec's profiles, with `wfcodec bench`.

For each sequence (the built-in talking head and the shared standard
sequences when present) it sweeps `--levels` for the paper and predictive
profiles and `--max-error` for the low-delay profile, reads bits per vertex
per frame (frames only, the model excluded) and the Karni-Gotsman error of
the decoded frames, and interpolates bpvf at fixed KG values (log-log
between the two nearest points of a sweep). Prints a Markdown table, writes
every point as JSON, and draws the RD curves.

    tools/bench_rd.py --wfcodec build/tools/wfcodec --data ../shared/data \\
        --peers build/tools/bench_peers --json rd.json --plot docs/images/rd-profiles.png

--peers adds meshoptimizer (16-bit temporal deltas of a 8..16-bit grid,
meshopt_encodeVertexBuffer, zstd -19; tools/bench_peers.c) on the same
frames of the shared sequences; --speed N adds encode/decode M samples/s
(thread CPU time, median of N runs) of every method on horse-gallop.
"""
import argparse
import json
import math
import os
import subprocess
import sys

KG_TARGETS = [0.5, 0.2, 0.1, 0.05, 0.02]
LEVELS = [16, 32, 64, 128, 256, 512, 1024, 2048, 4096, 8192, 16384, 32768]
# multiples of the low-delay profile's automatic max_error (1/4096 of the extent)
ERROR_SCALES = [32, 16, 8, 4, 2, 1, 0.5, 0.25, 0.125, 0.0625]
SEQUENCES = ["horse-gallop", "chickenCrossing", "pcow"]


def bench(wfcodec, seq_args, coding):
    cmd = [wfcodec, "bench", "--runs", "1", "--json"] + seq_args + coding
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def interpolate(points, kg):
    """bpvf at kg, log-log between the bracketing points; None outside."""
    pts = sorted((p["kg_error"], p["bpvf"]) for p in points if p["kg_error"] > 0)
    for (k0, b0), (k1, b1) in zip(pts, pts[1:]):
        if k0 <= kg <= k1 and k1 > k0:
            t = (math.log(kg) - math.log(k0)) / (math.log(k1) - math.log(k0))
            return math.exp(math.log(b0) + t * (math.log(b1) - math.log(b0)))
    return None


def sweep(wfcodec, seq_args, log):
    res = {}
    for profile in ("paper", "predictive"):
        pts = []
        for lv in LEVELS:
            j = bench(wfcodec, seq_args, ["--profile", profile, "--levels", str(lv)])
            pts.append({"levels": lv, "bpvf": j["bpvf"], "kg_error": j["kg_error"],
                        "psnr_db": j["psnr_db"]})
            log(f"  {profile:10s} levels {lv:6d}: {j['bpvf']:7.3f} bpvf, KG {j['kg_error']:.4f}")
            if j["kg_error"] < min(KG_TARGETS) / 2:
                break
        res[profile] = pts
    auto = bench(wfcodec, seq_args, ["--profile", "lowdelay"])["max_abs_error"]
    pts = []
    for sc in ERROR_SCALES:
        e = auto * sc
        j = bench(wfcodec, seq_args, ["--profile", "lowdelay", "--max-error", "%.6g" % e])
        pts.append({"max_error": e, "bpvf": j["bpvf"], "kg_error": j["kg_error"],
                    "psnr_db": j["psnr_db"], "max_abs_error": j["max_abs_error"]})
        log(f"  {'lowdelay':10s} max-error {e:.3g}: {j['bpvf']:7.3f} bpvf, KG {j['kg_error']:.4f}")
        if j["kg_error"] < min(KG_TARGETS) / 2:
            break
    res["lowdelay"] = pts
    return res


PEER_BITS = [8, 9, 10, 11, 12, 13, 14, 16]


def peer_sweep(bench_peers, seq_args, log, runs=1):
    pts = []
    for b in PEER_BITS:
        cmd = [bench_peers, "--bits", str(b), "--runs", str(runs)] + seq_args
        j = json.loads(subprocess.run(cmd, check=True, capture_output=True,
                                      text=True).stdout.strip().splitlines()[-1])
        pts.append(j)
        log(f"  {'meshopt':10s} bits {b:2d}: {j['bpvf']:7.3f} bpvf, KG {j['kg_error']:.4f}")
    return pts


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--wfcodec", default="build/tools/wfcodec")
    ap.add_argument("--data", default=os.environ.get("WF_DATA_DIR", ""))
    ap.add_argument("--json", help="write every point here")
    ap.add_argument("--plot", help="write the RD curves (PNG) here")
    ap.add_argument("--peers", help="the bench_peers program (meshoptimizer + zstd)")
    ap.add_argument("--speed", type=int, default=0, help="runs of the speed table (0: none)")
    ap.add_argument("--from-json", help="no sweep: table and plot from a --json file")
    args = ap.parse_args()

    def log(msg):
        print(msg, file=sys.stderr)

    inputs = [("talking-head", [])]
    for s in SEQUENCES:
        d = os.path.join(args.data, s) if args.data else ""
        if d and os.path.isfile(os.path.join(d, "mesh.obj")):
            inputs.append((s, ["--mesh", os.path.join(d, "mesh.obj"),
                               "--animation", os.path.join(d, "anim.pc2")]))
    if len(inputs) == 1 and not args.from_json:
        log("shared sequences not found (--data): only the talking head")

    results = {}
    if args.from_json:
        with open(args.from_json) as f:
            results = json.load(f)
        args.speed = 0
    for name, seq_args in ([] if args.from_json else inputs):
        log(name)
        results[name] = sweep(args.wfcodec, seq_args, log)
        if args.peers and seq_args:
            results[name]["meshopt+zstd"] = peer_sweep(args.peers, seq_args, log)

    head = "| sequence | profile | " + " | ".join(f"KG {k} %" for k in KG_TARGETS) + \
           " | low-delay / predictive at KG 0.1 |"
    print(head)
    print("|---|---|" + "---:|" * (len(KG_TARGETS) + 1))
    for name, res in results.items():
        for profile in [p for p in ("paper", "predictive", "lowdelay", "meshopt+zstd") if p in res]:
            vals = [interpolate(res[profile], k) for k in KG_TARGETS]
            cells = ["%.2f" % v if v is not None else "-" for v in vals]
            ratio = ""
            if profile == "lowdelay":
                a = interpolate(res["lowdelay"], 0.1)
                b = interpolate(res["predictive"], 0.1)
                ratio = "%.2f" % (a / b) if a and b else "-"
            print(f"| {name} | {profile} | " + " | ".join(cells) + f" | {ratio} |")

    if args.speed and "horse-gallop" in dict(inputs):
        seq_args = dict(inputs)["horse-gallop"]
        print()
        print(f"horse-gallop, median of {args.speed} runs, thread CPU time, M samples/s:")
        print()
        print("| method | encode | decode | bpvf | KG % |")
        print("|---|---:|---:|---:|---:|")
        runs = ["--runs", str(args.speed)]
        for label, coding in (("paper, 256 levels", ["--profile", "paper"]),
                              ("predictive, 256 levels", ["--profile", "predictive"]),
                              ("lowdelay, auto max-error", ["--profile", "lowdelay"])):
            j = bench(args.wfcodec, seq_args + runs[:0], coding + runs)
            print(f"| {label} | {j['encode_msamples_per_s']:.1f} | {j['decode_msamples_per_s']:.1f} "
                  f"| {j['bpvf']:.2f} | {j['kg_error']:.3f} |")
        if args.peers:
            cmd = [args.peers, "--bits", "10", "--runs", str(args.speed)] + seq_args
            j = json.loads(subprocess.run(cmd, check=True, capture_output=True,
                                          text=True).stdout.strip().splitlines()[-1])
            print(f"| meshopt + zstd -19, 10 bits | {j['encode_msamples_per_s']:.1f} "
                  f"| {j['decode_msamples_per_s']:.1f} | {j['bpvf']:.2f} | {j['kg_error']:.3f} |")

    if args.json and not args.from_json:
        with open(args.json, "w") as f:
            json.dump(results, f, indent=1)
    if args.plot:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, axes = plt.subplots(1, len(results), figsize=(4.2 * len(results), 3.8),
                                 squeeze=False)
        for ax, (name, res) in zip(axes[0], results.items()):
            for profile, style in (("paper", "s-"), ("predictive", "o-"), ("lowdelay", "^-"),
                                   ("meshopt+zstd", "x--")):
                if profile not in res:
                    continue
                pts = sorted(res[profile], key=lambda p: p["kg_error"])
                ax.plot([p["kg_error"] for p in pts], [p["bpvf"] for p in pts], style,
                        label=profile, markersize=4)
            ax.set_xscale("log")
            ax.set_xlim(0.01, 1.0)
            ax.invert_xaxis()
            ax.set_title(name)
            ax.set_xlabel("KG error (%)")
            ax.grid(True, which="both", alpha=0.3)
        axes[0][0].set_ylabel("bits per vertex per frame")
        axes[0][-1].legend()
        fig.tight_layout()
        fig.savefig(args.plot, dpi=110)
        log(f"wrote {args.plot}")


if __name__ == "__main__":
    main()
