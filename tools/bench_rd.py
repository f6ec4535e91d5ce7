#!/usr/bin/env python3
"""Rate-distortion and speed of the codec's profiles and of the peers, in one run.

For each sequence (the built-in talking head and the shared standard
sequences when present) it sweeps `wfcodec bench` for every profile of
--profiles (`--levels` for paper and predictive, `--max-error` for any
other: lowdelay, segment) and every peer of --peers on the same frames,
reads bits per vertex per frame (frames only, the model excluded) and the
Karni-Gotsman error of the decoded frames (wf_metrics for all of them),
keeps the Pareto front of each method and interpolates bpvf at fixed KG
values (log-log between the two nearest points). Prints one Markdown table
per KG value (rows: sequences; columns: profiles, then peers), then a speed
table: every profile and every peer at its sweep point nearest KG 0.1 % on
one sequence, encode/decode M samples/s (thread CPU time, median of --speed
runs). Writes every point as JSON and draws the RD curves.

    tools/bench_rd.py --wfcodec build/tools/wfcodec --data ../shared/data \\
        --speed 5 --json rd.json --plot docs/images/rd-profiles.png

The peers (docs/peers.md; programs next to wfcodec, each built only when
its libraries are installed, skipped when absent):
  meshopt  meshoptimizer vertex codec, temporal deltas, zstd -19 (bench_peers)
  draco    Draco 1.5 edgebreaker per frame, connectivity subtracted (bench_draco)
  xz       one grid, temporal prediction order 1 or 2, xz, whole sequence (bench_xz)
  pca      PCA of the trajectories, k components, quantised, xz (bench_pca)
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
LEVEL_PROFILES = ("paper", "predictive")
SEQUENCES = ["horse-gallop", "chickenCrossing", "pcow"]

# peer name -> (label, program, list of option lists of the sweep)
PEERS = {
    "meshopt": ("meshopt+zstd", "bench_peers",
                [["--bits", str(b)] for b in (8, 9, 10, 11, 12, 13, 14, 16)]),
    "draco": ("draco", "bench_draco",
              [["--qp", str(q), "--cl", "10"] for q in range(8, 21)]),
    "xz": ("grid+xz", "bench_xz",
           [["--bits", str(b), "--order", str(o)] for o in (1, 2) for b in range(8, 18)]),
    "pca": ("pca+xz", "bench_pca",
            [["--k", "4,8,12,16,24,32,48,64,96,128,192,256",
              "--bits", "6,8,10,12,14,16"]]),
}


def log(msg):
    print(msg, file=sys.stderr, flush=True)


def run_json(cmd):
    """The JSON lines a program prints (every line that parses)."""
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    return [json.loads(line) for line in out.splitlines() if line.startswith("{")]


def point(j, coding):
    return {"coding": coding, "bpvf": j["bpvf"], "kg_error": j["kg_error"],
            "psnr_db": j["psnr_db"], "max_abs_error": j["max_abs_error"]}


def bench(wfcodec, seq_args, coding, runs=1):
    return run_json([wfcodec, "bench", "--runs", str(runs), "--json"] + seq_args + coding)[-1]


def front(points):
    """The Pareto front: no other point has both less error and fewer bits."""
    pts = sorted((p for p in points if p["kg_error"] and p["kg_error"] > 0),
                 key=lambda p: (p["kg_error"], p["bpvf"]))
    out = []
    for p in pts:
        if not out or p["bpvf"] < out[-1]["bpvf"]:
            out.append(p)
    return out


def interpolate(points, kg):
    """bpvf at kg, log-log between the bracketing points of the front; None outside."""
    pts = [(p["kg_error"], p["bpvf"]) for p in front(points)]
    for (k0, b0), (k1, b1) in zip(pts, pts[1:]):
        if k0 <= kg <= k1 and k1 > k0:
            t = (math.log(kg) - math.log(k0)) / (math.log(k1) - math.log(k0))
            return math.exp(math.log(b0) + t * (math.log(b1) - math.log(b0)))
    return None


def sweep_profile(wfcodec, seq_args, profile):
    pts = []
    if profile in LEVEL_PROFILES:
        codings = [["--profile", profile, "--levels", str(lv)] for lv in LEVELS]
    else:
        auto = bench(wfcodec, seq_args, ["--profile", profile])["max_abs_error"]
        codings = [["--profile", profile, "--max-error", "%.6g" % (auto * sc)]
                   for sc in ERROR_SCALES]
    for coding in codings:
        j = bench(wfcodec, seq_args, coding)
        pts.append(point(j, coding))
        log(f"  {profile:12s} {' '.join(coding[2:]):22s} {j['bpvf']:7.3f} bpvf, "
            f"KG {j['kg_error']:.4f}")
        if j["kg_error"] < min(KG_TARGETS) / 2:
            break
    return pts


def sweep_peer(program, seq_args, options):
    """Each option list; a list that differs from a done one only in its first
    value (the sweep's, finer and finer) is skipped past the table's range."""
    pts, done = [], set()
    for opts in options:
        if tuple(opts[2:]) in done:
            continue
        for j in run_json([program, "--runs", "1"] + opts + seq_args):
            if len(options) > 1 and j["kg_error"] < min(KG_TARGETS) / 2:
                done.add(tuple(opts[2:]))
            coding = opts if len(options) > 1 else [
                x for k, v in j["params"].items() if k in ("k", "bits")
                for x in ("--" + k, str(v))]
            pts.append(point(j, coding))
            log(f"  {j['peer']:12s} {json.dumps(j['params'])[:60]:22s} {j['bpvf']:7.3f} bpvf, "
                f"KG {j['kg_error']:.4f}")
    return pts


def load_average():
    try:
        with open("/proc/loadavg") as f:
            return " ".join(f.read().split()[:3])
    except OSError:
        return "?"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--wfcodec", default="build/tools/wfcodec")
    ap.add_argument("--tools", help="where the peer programs are (default: wfcodec's directory)")
    ap.add_argument("--data", default=os.environ.get("WF_DATA_DIR", ""))
    ap.add_argument("--profiles", default="paper,predictive,lowdelay",
                    help="comma-separated wfcodec profiles (paper and predictive sweep "
                         "--levels, any other --max-error)")
    ap.add_argument("--peers", default="meshopt,draco,xz,pca",
                    help="comma-separated peers of " + ",".join(PEERS) + " ('' for none)")
    ap.add_argument("--sequences", default="talking-head," + ",".join(SEQUENCES),
                    help="comma-separated: talking-head and folders of --data")
    ap.add_argument("--frames", type=int, default=0, help="the first N frames only (0: all)")
    ap.add_argument("--speed", type=int, default=0, help="runs of the speed table (0: none)")
    ap.add_argument("--speed-sequence", default="horse-gallop")
    ap.add_argument("--json", help="write every point here")
    ap.add_argument("--plot", help="write the RD curves (PNG) here")
    ap.add_argument("--from-json", help="no sweep: tables and plot from a --json file")
    args = ap.parse_args()

    profiles = [p for p in args.profiles.split(",") if p]
    tools = args.tools or os.path.dirname(os.path.abspath(args.wfcodec))
    peers = []
    for name in [p for p in args.peers.split(",") if p]:
        if name not in PEERS:
            ap.error(f"unknown peer {name} (one of {', '.join(PEERS)})")
        label, prog, options = PEERS[name]
        path = os.path.join(tools, prog)
        if os.access(path, os.X_OK):
            peers.append((label, path, options))
        else:
            log(f"peer {name}: {path} not built (its library is missing): skipped")
    frame_args = ["--frames", str(args.frames)] if args.frames else []

    inputs = []
    for s in [s for s in args.sequences.split(",") if s]:
        if s == "talking-head":
            inputs.append((s, frame_args))
            continue
        d = os.path.join(args.data, s) if args.data else ""
        if d and os.path.isfile(os.path.join(d, "mesh.obj")):
            inputs.append((s, ["--mesh", os.path.join(d, "mesh.obj"),
                               "--animation", os.path.join(d, "anim.pc2")] + frame_args))
        elif not args.from_json:
            log(f"{s}: not found in --data '{args.data}': skipped")

    results = {}
    if args.from_json:
        with open(args.from_json) as f:
            results = json.load(f)
        args.speed = 0
    for name, seq_args in ([] if args.from_json else inputs):
        log(name)
        res = {}
        for profile in profiles:
            try:
                res[profile] = sweep_profile(args.wfcodec, seq_args, profile)
            except subprocess.CalledProcessError as e:
                # an unknown profile (one another branch adds) or a failing one
                why = (e.stderr or "").strip().splitlines()[:1]
                log(f"  {profile}: {' '.join(e.cmd)} failed: {' '.join(why)}: skipped")
        # the peers read files: not the built-in talking head
        if "--mesh" in seq_args:
            for label, path, options in peers:
                res[label] = sweep_peer(path, seq_args, options)
        results[name] = res

    methods = []
    for res in results.values():
        for m in res:
            if m not in methods:
                methods.append(m)
    for kg in KG_TARGETS:
        print(f"\nbpvf at KG = {kg} % (\"-\": the sweep does not reach it)\n")
        print("| sequence | " + " | ".join(methods) + " |")
        print("|---|" + "---:|" * len(methods))
        for name, res in results.items():
            cells = []
            for m in methods:
                v = interpolate(res[m], kg) if m in res else None
                cells.append("%.2f" % v if v is not None else "-")
            print(f"| {name} | " + " | ".join(cells) + " |")

    speed = []
    if args.speed and args.speed_sequence in dict(inputs) and args.speed_sequence in results:
        seq_args = dict(inputs)[args.speed_sequence]
        res = results[args.speed_sequence]
        load0 = load_average()
        for m, pts in res.items():
            pts = front(pts)
            if not pts:
                continue
            best = min(pts, key=lambda p: abs(math.log(p["kg_error"] / 0.1)))
            if m in profiles:
                j = bench(args.wfcodec, seq_args, best["coding"], args.speed)
            else:
                path = next(p for label, p, _ in peers if label == m)
                j = run_json([path, "--runs", str(args.speed)] + best["coding"] + seq_args)[-1]
            speed.append((m, " ".join(best["coding"]), j))
            log(f"  speed {m}: {j['encode_msamples_per_s']:.2f} / "
                f"{j['decode_msamples_per_s']:.2f} M samples/s")
        print(f"\n{args.speed_sequence}, each method at its sweep point nearest KG 0.1 %, "
              f"median of {args.speed} runs, thread CPU time, M samples/s "
              f"(load average {load0} before, {load_average()} after):\n")
        print("| method | setting | encode | decode | bpvf | KG % |")
        print("|---|---|---:|---:|---:|---:|")
        for m, setting, j in speed:
            print(f"| {m} | {setting} | {j['encode_msamples_per_s']:.1f} "
                  f"| {j['decode_msamples_per_s']:.1f} | {j['bpvf']:.2f} | {j['kg_error']:.3f} |")

    if args.json and not args.from_json:
        with open(args.json, "w") as f:
            json.dump(results, f, indent=1)
    if args.plot:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        import matplotlib.ticker
        styles = ["s-", "o-", "^-", "v-", "D-", "x--", "+--", "*--", "1--", "2--"]
        fig, axes = plt.subplots(1, len(results), figsize=(4.2 * len(results), 3.8),
                                 squeeze=False)
        for ax, (name, res) in zip(axes[0], results.items()):
            for i, m in enumerate(methods):
                if m not in res or not front(res[m]):
                    continue
                pts = front(res[m])
                ax.plot([p["kg_error"] for p in pts], [p["bpvf"] for p in pts],
                        styles[i % len(styles)], label=m, markersize=4)
            ax.set_xscale("log")
            ax.set_yscale("log")
            ax.yaxis.set_major_formatter(matplotlib.ticker.FormatStrFormatter("%g"))
            ax.yaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
            ax.set_xlim(0.01, 1.0)
            ax.invert_xaxis()
            ax.set_title(name)
            ax.set_xlabel("KG error (%)")
            ax.grid(True, which="both", alpha=0.3)
        axes[0][0].set_ylabel("bits per vertex per frame")
        handles, labels = [], []
        for ax in axes[0]:
            for h, lab in zip(*ax.get_legend_handles_labels()):
                if lab not in labels:
                    handles.append(h)
                    labels.append(lab)
        axes[0][-1].legend(handles, labels, fontsize=7)
        fig.tight_layout()
        fig.savefig(args.plot, dpi=110)
        log(f"wrote {args.plot}")


if __name__ == "__main__":
    main()
