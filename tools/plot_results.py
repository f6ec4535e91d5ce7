#!/usr/bin/env python3
"""Plots the loss experiments and the compression figures into docs/images.

A developer tool, not used by the build or the tests. It runs the built
tools (or reuses their JSON from --cache) and writes:

  figure5-psnr-vs-loss.png  mean node PSNR against frame loss for Skin and
                            Teeth, I-frames none/30/15/8 (the paper's
                            Figure 5 layout), b = 2, 3, 4, cumulative and
                            non-cumulative patterns, repeat concealment
  concealment.png           repeat against extrapolate concealment
  bits-vs-levels.png        bits per sample against quantiser levels for
                            the talking head and the three shared sequences

Usage:
  tools/plot_results.py [--build build] [--data ../shared/data]
                        [--out docs/images] [--cache DIR] [--reuse]
  tools/plot_results.py --loss RESULT.json --out RESULT.png
  tools/plot_results.py --netlab TABLE.csv --out RESULT.png

The second form plots one `wfloss --json` result, whatever its sweep: mean
PSNR over all nodes against the measured frame loss, one panel per pattern
and concealment, one line per I-frame interval and burst length. It is what
`wfloss --plot RESULT.png` runs. The third plots the CSV of `wfnetlab table`
(what pipelines/experiment-loss.sh writes): mean PSNR against the loss rate,
one panel per repair (plain, PLI, FEC, PLI+FEC), one line per I-frame
interval, +-1 sd over the seeds as a band.

Needs matplotlib:  apt-get install python3-matplotlib and run it with
/usr/bin/python3 (or pip install matplotlib for another interpreter).
"""
import argparse
import json
import os
import subprocess
import sys

try:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:
    sys.exit("plot_results.py needs matplotlib for %s: apt-get install python3-matplotlib "
             "(Debian/Ubuntu; then run it with /usr/bin/python3) or pip install matplotlib"
             % sys.executable)

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
KEY_LABEL = {0: "no I-frames", 30: "I-frame every 30", 15: "I-frame every 15", 8: "I-frame every 8"}
BURST_COLOR = {2: "tab:blue", 3: "tab:orange", 4: "tab:green"}
SEQUENCES = ["horse-gallop", "chickenCrossing", "pcow"]
EXTRA_LEVELS = [4, 8, 16, 512, 1024, 4096]


def run_json(cmd, cache, name, reuse):
    """Runs cmd (a list) and returns its JSON stdout, cached in cache/name."""
    path = os.path.join(cache, name)
    if reuse and os.path.exists(path):
        with open(path) as f:
            return json.load(f)
    print("running:", " ".join(cmd), file=sys.stderr)
    out = subprocess.run(cmd, check=True, stdout=subprocess.PIPE).stdout
    with open(path, "wb") as f:
        f.write(out)
    return json.loads(out)


def rows(loss, **want):
    out = [r for r in loss if all(r[k] == v for k, v in want.items())]
    return sorted(out, key=lambda r: r["rate"])


def series(rs, node):
    """x = measured loss (%), mean and sd of the node's PSNR over the seeds."""
    x, y, sd = [], [], []
    for r in rs:
        st = r["psnr"][node]
        if st["mean"] is None:
            continue
        x.append(r["loss"]["mean"])
        y.append(st["mean"])
        sd.append(st["sd"] or 0.0)
    return x, y, sd


def figure5(d, out):
    keys = [30, 15, 8, 0]  # the paper: 6 plots with I-frames above, 2 without below
    nodes = ["Skin", "Teeth"]
    fig, axes = plt.subplots(len(keys), 2, figsize=(10, 13), sharex=True)
    for i, k in enumerate(keys):
        for j, node in enumerate(nodes):
            ax = axes[i][j]
            for b in (2, 3, 4):
                x, y, sd = series(rows(d["loss"], pattern="cumulative", concealment="repeat",
                                       burst=b, key_int=k), node)
                ax.plot(x, y, "-", color=BURST_COLOR[b], lw=1.6, label="b = %d, cumulative" % b)
                ax.fill_between(x, [a - s for a, s in zip(y, sd)], [a + s for a, s in zip(y, sd)],
                                color=BURST_COLOR[b], alpha=0.15, lw=0)
                x, y, _ = series(rows(d["loss"], pattern="noncumulative", concealment="repeat",
                                      burst=b, key_int=k), node)
                ax.plot(x, y, ":", marker=".", ms=3, color=BURST_COLOR[b], lw=0.9,
                        label="b = %d, non-cumulative" % b)
            ax.set_title("%s, %s" % (node, KEY_LABEL[k]), fontsize=10)
            ax.set_ylim(0, 70)
            ax.set_xlim(0, 30.5)
            ax.grid(True, alpha=0.3)
            if j == 0:
                ax.set_ylabel("mean node PSNR (dB)")
            if i == len(keys) - 1:
                ax.set_xlabel("frame loss rate (%)")
    axes[0][0].legend(fontsize=7, loc="upper right", ncol=2)
    fig.suptitle("Talking head, %d frames, %d levels, repeat concealment: mean over %d seeds "
                 "(band: +-1 sd)" % (d["frames"], d["levels"], d["seeds"]), fontsize=11)
    fig.tight_layout(rect=(0, 0, 1, 0.98))
    fig.savefig(out, dpi=90)
    plt.close(fig)


def concealment(d, out):
    keys = [0, 15]
    nodes = ["Skin", "Teeth", "all"]
    fig, axes = plt.subplots(len(keys), len(nodes), figsize=(12, 7), sharex=True)
    low = 0.0  # long extrapolated bursts reach errors beyond R: PSNR below 0 dB
    for i, k in enumerate(keys):
        for j, node in enumerate(nodes):
            ax = axes[i][j]
            for conc, style, color in (("repeat", "-", "tab:blue"), ("extrapolate", "--", "tab:red")):
                x, y, sd = series(rows(d["loss"], pattern="cumulative", concealment=conc,
                                       burst=3, key_int=k), node)
                ax.plot(x, y, style, color=color, lw=1.6, label=conc)
                low = min([low] + [a - s for a, s in zip(y, sd)])
                ax.fill_between(x, [a - s for a, s in zip(y, sd)], [a + s for a, s in zip(y, sd)],
                                color=color, alpha=0.15, lw=0)
            ax.set_title("%s, %s" % ("whole model" if node == "all" else node, KEY_LABEL[k]),
                         fontsize=10)
            ax.axhline(0, color="black", lw=0.6)
            ax.grid(True, alpha=0.3)
            if j == 0:
                ax.set_ylabel("mean PSNR (dB)")
            if i == len(keys) - 1:
                ax.set_xlabel("frame loss rate (%)")
    for ax in axes.flat:
        ax.set_ylim(5 * (low // 5), 70)
    axes[0][0].legend(fontsize=9)
    fig.suptitle("Concealment of lost frames: repeat (the paper's replenishment) against "
                 "extrapolate; cumulative patterns, b = 3, %d seeds" % d["seeds"], fontsize=11)
    fig.tight_layout(rect=(0, 0, 1, 0.96))
    fig.savefig(out, dpi=90)
    plt.close(fig)


def bits_vs_levels(inputs, out):
    """inputs: name -> list of bench results (one per levels value, key_int 0)."""
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.8))
    markers = ["o", "s", "^", "D"]
    for (name, results), m in zip(inputs.items(), markers):
        results = sorted(results, key=lambda r: r["levels"])
        lv = [r["levels"] for r in results]
        every = [sum(r["bits_per_sample"].values()) / 3 for r in results]
        coded = [sum(r["bits_per_coded_sample"].values()) / 3 for r in results]
        axes[0].plot(lv, every, "-", marker=m, ms=4, label=name)
        axes[1].plot(lv, coded, "-", marker=m, ms=4, label=name)
    for ax, title in ((axes[0], "per input sample (every vertex, every frame)"),
                      (axes[1], "per coded (non-zero) sample, masks included")):
        ax.set_xscale("log", base=2)
        ax.set_xlabel("quantiser levels")
        ax.set_ylabel("bits per sample (mean of x, y, z)")
        ax.set_title(title, fontsize=10)
        ax.grid(True, which="both", alpha=0.3)
    axes[1].legend(fontsize=9)
    fig.suptitle("Compression against quantiser levels (paper profile, sequence ranges, "
                 "I-frame only at frame 1)", fontsize=11)
    fig.tight_layout(rect=(0, 0, 1, 0.95))
    fig.savefig(out, dpi=90)
    plt.close(fig)


def loss_plot(d, out):
    """One wfloss --json result: PSNR (all nodes) against measured loss."""
    panels = sorted({(r["pattern"], r["concealment"]) for r in d["loss"]})
    keys = sorted({r["key_int"] for r in d["loss"]})
    bursts = sorted({r["burst"] for r in d["loss"]})
    styles = ["-", "--", ":", "-."]
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    fig, axes = plt.subplots(1, len(panels), figsize=(5.5 * len(panels), 4.5), squeeze=False)
    for ax, (pattern, conceal) in zip(axes[0], panels):
        for i, k in enumerate(keys):
            for j, b in enumerate(bursts):
                x, y, sd = series(rows(d["loss"], pattern=pattern, concealment=conceal,
                                       burst=b, key_int=k), "all")
                if not x:
                    continue
                c = colors[i % len(colors)]
                ax.plot(x, y, styles[j % len(styles)], color=c, marker=".", ms=3, lw=1.2,
                        label="%s, b = %g" % (KEY_LABEL.get(k, "I-frame every %d" % k), b))
                ax.fill_between(x, [a - e for a, e in zip(y, sd)], [a + e for a, e in zip(y, sd)],
                                color=c, alpha=0.12, lw=0)
        ax.set_title("%s loss, %s concealment" % (pattern, conceal), fontsize=10)
        ax.set_xlabel("frame loss rate (%)")
        ax.set_ylabel("mean PSNR, all nodes (dB)")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle("%s, %d frames, %d levels: mean over %d seeds (band: +-1 sd)"
                 % (d["input"], d["frames"], d["levels"], d["seeds"]), fontsize=11)
    fig.tight_layout(rect=(0, 0, 1, 0.95))
    fig.savefig(out, dpi=90)
    plt.close(fig)


def netlab_plot(path, out):
    """The CSV of `wfnetlab table`: PSNR against loss, a panel per repair."""
    import csv
    import statistics
    with open(path) as f:
        lines = f.read().splitlines()
    head = [i for i, l in enumerate(lines) if l.startswith("loss_percent,")]
    if not head:
        sys.exit("%s has no wfnetlab table CSV (no loss_percent,... header)" % path)
    cells = {}
    for r in csv.DictReader(lines[head[0]:]):
        if r["error"] or not r["mean_psnr_db"] or r["mean_psnr_db"] == "nan":
            continue
        key = (r["pli"] == "1", int(r["fec_percent"]) > 0, r["key_int"], float(r["loss_percent"]))
        cells.setdefault(key, []).append(float(r["mean_psnr_db"]))
    if not cells:
        sys.exit("%s: no session decoded a frame" % path)
    panels = [(False, False, "plain"), (True, False, "PLI"), (False, True, "FEC"),
              (True, True, "PLI + FEC")]
    keys = sorted({k[2] for k in cells}, key=lambda k: (k != "never", int(k) if k.isdigit() else 0))
    fig, axes = plt.subplots(1, 4, figsize=(16, 4.2), sharey=True)
    for ax, (pli, fec, title) in zip(axes, panels):
        for k in keys:
            xs = sorted({c[3] for c in cells if c[:3] == (pli, fec, k)})
            if not xs:
                continue
            ys = [statistics.mean(cells[(pli, fec, k, x)]) for x in xs]
            # sample sd, as the table prints it
            sd = [statistics.stdev(cells[(pli, fec, k, x)]) if len(cells[(pli, fec, k, x)]) > 1
                  else 0.0 for x in xs]
            label = "no I-frames" if k == "never" else "I-frame every %s" % k
            line, = ax.plot(xs, ys, marker="o", ms=3, lw=1.2, label=label)
            ax.fill_between(xs, [y - e for y, e in zip(ys, sd)], [y + e for y, e in zip(ys, sd)],
                            color=line.get_color(), alpha=0.15, lw=0)
        ax.set_title(title, fontsize=10)
        ax.set_xlabel("Gilbert loss on the mesh packets (%)")
        ax.grid(True, alpha=0.3)
    axes[0].set_ylabel("mean PSNR of the talking head (dB)")
    axes[0].legend(fontsize=8)
    seeds = max(len(v) for v in cells.values())
    fig.suptitle("Talking head over RTP (wfnetlab table): mean over up to %d seeds, band +-1 sd"
                 % seeds, fontsize=11)
    fig.tight_layout(rect=(0, 0, 1, 0.93))
    fig.savefig(out, dpi=90)
    plt.close(fig)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--loss", default=None,
                    help="plot this wfloss --json result to --out (a .png file) and stop")
    ap.add_argument("--build", default=os.path.join(ROOT, "build"))
    ap.add_argument("--data", default=os.environ.get("WF_DATA_DIR",
                                                     os.path.join(ROOT, "..", "shared", "data")))
    ap.add_argument("--out", default=os.path.join(ROOT, "docs", "images"))
    ap.add_argument("--cache", default=None, help="where the tools' JSON goes (default BUILD/results)")
    ap.add_argument("--reuse", action="store_true", help="reuse JSON already in the cache")
    ap.add_argument("--netlab", default=None,
                    help="plot this `wfnetlab table` output (its CSV) to --out (a .png file) and stop")
    a = ap.parse_args()
    if a.netlab:
        netlab_plot(a.netlab, a.out)
        return
    if a.loss:
        with open(a.loss) as f:
            d = json.load(f)
        if "loss" not in d:
            sys.exit("%s has no loss sweep (wfloss --table2 results have none)" % a.loss)
        loss_plot(d, a.out)
        return
    cache = a.cache or os.path.join(a.build, "results")
    os.makedirs(cache, exist_ok=True)
    os.makedirs(a.out, exist_ok=True)
    wfloss = os.path.join(a.build, "tools", "wfloss")
    wfcodec = os.path.join(a.build, "tools", "wfcodec")
    for tool in (wfloss, wfcodec):
        if not os.access(tool, os.X_OK):
            sys.exit("%s is not built (meson setup %s && ninja -C %s)" % (tool, a.build, a.build))

    d = run_json([wfloss, "--json", "--concealment", "repeat,extrapolate"], cache, "wfloss.json",
                 a.reuse)
    figure5(d, os.path.join(a.out, "figure5-psnr-vs-loss.png"))
    concealment(d, os.path.join(a.out, "concealment.png"))

    inputs = {}
    sources = [("talking-head", [])]
    for name in SEQUENCES:
        folder = os.path.join(a.data, name)
        if os.path.isdir(folder):
            sources.append((name, ["--mesh", os.path.join(folder, "mesh.obj"),
                                   "--animation", os.path.join(folder, "anim.pc2")]))
        else:
            print("no %s in %s: left out of the plot" % (name, a.data), file=sys.stderr)
    for name, args in sources:
        t1 = run_json([wfcodec, "bench", "--table1", "--json"] + args, cache,
                      "table1-%s.json" % name, a.reuse)
        results = [r for r in t1["table1"] if r["key_int"] == 0]
        for lv in EXTRA_LEVELS:
            results.append(run_json([wfcodec, "bench", "--json", "--runs", "1", "--levels", str(lv)]
                                    + args, cache, "bench-%s-%d.json" % (name, lv), a.reuse))
        inputs[name] = results
    bits_vs_levels(inputs, os.path.join(a.out, "bits-vs-levels.png"))
    print("wrote figure5-psnr-vs-loss.png, concealment.png, bits-vs-levels.png to", a.out)


if __name__ == "__main__":
    main()
