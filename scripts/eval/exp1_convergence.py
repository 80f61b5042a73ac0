#!/usr/bin/env python3
"""Figure 9 of the paper from aam25d-eval-convergence's CSVs (scripts/eval/exp1_convergence.sh).

  exp1_convergence.py --fits fits.csv --iterations iterations.csv --out DIR [--log LOG]
                      [--title T] [--rate-k K] [--assert-at-least ALG,K,SHARE]...
                      [--assert-better A,B,K,MARGIN]...

Writes DIR/fig9a_frequency.png (share of converged trials vs k, one line per algorithm),
DIR/fig9b_rate.png (mean 2D RMS vs iteration over the converged trials: averaged over every
k > 0 as the paper's "average rate of convergence", and at k = --rate-k), DIR/summary.md and
DIR/fig9c_start_rms.png (share converged vs the start's 2D RMS in pixels, bins with >= 5
fits; not in the paper), DIR/iterations_to_converge.csv (algorithm, mean, median: iterations until the RMS first is
within the convergence threshold, over the converged trials with k > 0; fitter_mean,
fitter_median: the iterations the fitter ran until its own stopping rule; count).
--assert-at-least ALG,K,SHARE: ALG converges in at least SHARE (0..1) of the trials at k = K.
--assert-better A,B,K,MARGIN: A's share at k = K exceeds B's by at least MARGIN.
A violated bound prints what was measured and exits 1.
"""
import argparse
import os
import statistics
import sys
from collections import defaultdict

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import plotlib  # noqa: E402

ORDER = ["po2d", "sic2d", "po2d3d", "sic2d3d", "nfa", "enfa", "sfa", "esfa"]
TWO_D = {"po2d", "sic2d", "po2d3d", "sic2d3d"}
TABLE_K = [0.5, 1.0, 2.0, 3.0, 4.0]


def ordered(names):
    known = [a for a in ORDER if a in names]
    return known + sorted(n for n in names if n not in ORDER)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--fits", required=True)
    ap.add_argument("--iterations", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--log", help="the driver's log: its ground-truth lines go into the summary")
    ap.add_argument("--title", default="")
    ap.add_argument("--rate-k", type=float, default=2.0)
    ap.add_argument("--assert-at-least", action="append", default=[])
    ap.add_argument("--assert-better", action="append", default=[])
    args = ap.parse_args()

    fits = plotlib.read_csv(args.fits)
    if not fits:
        sys.exit(f"exp1_convergence.py: {args.fits} holds no fits")
    its = plotlib.read_csv(args.iterations)
    algos = ordered({r["algorithm"] for r in fits})
    ks = sorted({float(r["k"]) for r in fits})

    n = defaultdict(int)
    conv = defaultdict(int)
    start_rms = defaultdict(list)
    ms = defaultdict(list)
    to1 = defaultdict(list)
    fitter_its = defaultdict(list)
    per_iter_ms = defaultdict(list)
    for r in fits:
        a, k = r["algorithm"], float(r["k"])
        n[a, k] += 1
        start_rms[("2d" if a in TWO_D else "2.5d"), k].append(float(r["start_rms_px"]))
        ms[a].append(float(r["ms"]))
        if int(r["iterations"]) > 0:
            per_iter_ms[a].append(float(r["ms"]) / int(r["iterations"]))
        if r["converged"] == "1":
            conv[a, k] += 1
            if k > 0:
                fitter_its[a].append(int(r["iterations"]))
                if int(r["iterations_to_converge"]) >= 0:
                    to1[a].append(int(r["iterations_to_converge"]))

    def share(a, k):
        return conv[a, k] / n[a, k] if n[a, k] else float("nan")

    # Figure 9a.
    fig, ax = plotlib.figure("Frequency of convergence" + (f" ({args.title})" if args.title else ""),
                             "perturbation factor k (std = k sigma)", "converged (%)")
    for a in algos:
        plotlib.line(ax, a, ks, [100 * share(a, k) for k in ks])
    ax.set_ylim(-3, 103)
    plotlib.save(fig, os.path.join(args.out, "fig9a_frequency.png"))

    # Not in the paper: the share converged against the start's 2D RMS, since k sigma in the 2D
    # and 2.5D models' own parameter spaces moves the landmarks by different amounts.
    edges = [0, 2, 4, 6, 8, 10, 12.5, 15, 20, 25, 30, 40, 60]
    binned = defaultdict(lambda: [0, 0])
    for r in fits:
        if float(r["k"]) <= 0:
            continue
        x = float(r["start_rms_px"])
        for lo, hi in zip(edges, edges[1:]):
            if lo <= x < hi:
                b = binned[r["algorithm"], lo]
                b[0] += r["converged"] == "1"
                b[1] += 1
    fig, ax = plotlib.figure("Convergence vs start error" + (f" ({args.title})" if args.title else ""),
                             "start 2D point RMS against the ground truth (px, bins)", "converged (%)")
    for a in algos:
        xs, ys = [], []
        for lo, hi in zip(edges, edges[1:]):
            c, t = binned[a, lo]
            if t >= 5:
                xs.append((lo + hi) / 2)
                ys.append(100 * c / t)
        if xs:
            plotlib.line(ax, a, xs, ys)
    ax.set_ylim(-3, 103)
    plotlib.save(fig, os.path.join(args.out, "fig9c_start_rms.png"))

    # Figure 9b: two panels, averaged over k > 0 (count-weighted) and at --rate-k.
    curves_all = defaultdict(lambda: defaultdict(lambda: [0.0, 0]))
    curves_k = defaultdict(dict)
    for r in its:
        a, k, i = r["algorithm"], float(r["k"]), int(r["iteration"])
        m, c = float(r["mean_rms_px"]), int(r["count"])
        if k > 0:
            acc = curves_all[a][i]
            acc[0] += m * c
            acc[1] += c
        if abs(k - args.rate_k) < 1e-9:
            curves_k[a][i] = m
    fig, axes = plotlib.plt.subplots(1, 2, figsize=(10.5, 4.2), dpi=100, sharey=True)
    for ax, title, curves in (
        (axes[0], "averaged over k > 0", {a: {i: s / c for i, (s, c) in v.items() if c}
                                           for a, v in curves_all.items()}),
        (axes[1], f"k = {args.rate_k:g}", curves_k),
    ):
        ax.set_title("Rate of convergence, " + title, fontsize=11)
        ax.set_xlabel("iteration")
        ax.grid(True, alpha=0.3)
        for a in algos:
            if a in curves and curves[a]:
                xs = sorted(curves[a])
                plotlib.line(ax, a, xs, [curves[a][x] for x in xs])
        ax.set_yscale("log")
    axes[0].set_ylabel("mean 2D point RMS of converged trials (px)")
    plotlib.save(fig, os.path.join(args.out, "fig9b_rate.png"))

    # iterations_to_converge.csv
    def med(v):
        return statistics.median(v) if v else float("nan")

    def mean(v):
        return statistics.fmean(v) if v else float("nan")

    with open(os.path.join(args.out, "iterations_to_converge.csv"), "w") as f:
        f.write("algorithm,mean,median,fitter_mean,fitter_median,count\n")
        for a in algos:
            f.write(f"{a},{mean(to1[a]):.2f},{med(to1[a]):g},{mean(fitter_its[a]):.2f},"
                    f"{med(fitter_its[a]):g},{len(to1[a])}\n")

    # summary.md
    table_k = [k for k in TABLE_K if any(n[a, k] for a in algos)]
    trials = {n[a, k] for a in algos for k in ks}
    lines = [f"# Experiment 1: frequency and rate of convergence (figure 9){': ' + args.title if args.title else ''}",
             ""]
    if args.log and os.path.exists(args.log):
        lines += ["Driver output (models, ground truth):", "", "```"]
        with open(args.log) as f:
            for line in f:
                if line.startswith(("model ", "ground truth", "  ", "images used", "note")):
                    lines.append(line.rstrip())
        lines += ["```", ""]
    lines += [f"{len(fits)} fits; {'/'.join(str(t) for t in sorted(trials))} per algorithm and k. "
              "Converged: final 2D point RMS against the ground truth <= 1 px.", "",
              "Share of trials converged (%):", "",
              "| algorithm | " + " | ".join(f"k = {k:g}" for k in table_k)
              + " | iterations to 1 px (mean / median) | fitter iterations (mean) | ms per fit (median) | ms per iteration (median) |",
              "|---|" + "---:|" * (len(table_k) + 4)]
    for a in algos:
        lines.append(f"| {plotlib.style(a)[2]} | " + " | ".join(f"{100 * share(a, k):.1f}" for k in table_k)
                     + f" | {mean(to1[a]):.2f} / {med(to1[a]):g} | {mean(fitter_its[a]):.2f} | {med(ms[a]):.0f} | {med(per_iter_ms[a]):.1f} |")
    lines += ["", "Start RMS against the ground truth (median px; each model's own sigmas):", "",
              "| model | " + " | ".join(f"k = {k:g}" for k in ks) + " |",
              "|---|" + "---:|" * len(ks)]
    for kind in ("2d", "2.5d"):
        if any(start_rms[kind, k] for k in ks):
            lines.append(f"| {kind.upper()} | " + " | ".join(
                f"{med(start_rms[kind, k]):.2f}" if start_rms[kind, k] else "-" for k in ks) + " |")
    lines += ["", "Share converged at every k (%):", "",
              "| algorithm | " + " | ".join(f"{k:g}" for k in ks) + " |", "|---|" + "---:|" * len(ks)]
    for a in algos:
        lines.append(f"| {plotlib.style(a)[2]} | " + " | ".join(f"{100 * share(a, k):.0f}" for k in ks) + " |")
    lines.append("")

    failures = []
    for spec in args.assert_at_least:
        a, k, s = spec.split(",")
        got = share(a, float(k))
        ok = got >= float(s)
        lines.append(f"- bound: {a} converges in >= {100 * float(s):.0f} % at k = {k}: "
                     f"{100 * got:.1f} % ({'ok' if ok else 'VIOLATED'})")
        if not ok:
            failures.append(f"{a} converged in {100 * got:.1f} % of the trials at k = {k}, "
                            f"the bound is >= {100 * float(s):.0f} %")
    for spec in args.assert_better:
        a, b, k, margin = spec.split(",")
        sa, sb = share(a, float(k)), share(b, float(k))
        ok = sa - sb >= float(margin)
        lines.append(f"- bound: {a} converges more often than {b} at k = {k} by >= "
                     f"{100 * float(margin):.0f} points: {100 * sa:.1f} % vs {100 * sb:.1f} % "
                     f"({'ok' if ok else 'VIOLATED'})")
        if not ok:
            failures.append(f"{a} converged in {100 * sa:.1f} % and {b} in {100 * sb:.1f} % of "
                            f"the trials at k = {k}; the bound is a lead of >= "
                            f"{100 * float(margin):.0f} points")
    with open(os.path.join(args.out, "summary.md"), "w") as f:
        f.write("\n".join(lines) + "\n")
    print("\n".join(lines))
    if failures:
        for msg in failures:
            print(f"exp1_convergence: BOUND VIOLATED: {msg}", file=sys.stderr)
        sys.exit(1)


if __name__ == "__main__":
    main()
