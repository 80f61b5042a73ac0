"""Experiment 5 summary: the benchmark's ms per iteration beside the paper's table 2.

  exp5_cost.py --csv cost.csv --machine machine.txt --bench-log bench.log --png OUT.png
               [--iterations iterations_to_converge.csv] [--check]
"""
import argparse
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import plotlib  # noqa: E402

ORDER = ["po2d", "nfa", "enfa", "sic2d", "sfa", "esfa", "rnfa", "ernfa", "rsfa", "ersfa"]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--csv", required=True)
    ap.add_argument("--machine", required=True)
    ap.add_argument("--bench-log", required=True)
    ap.add_argument("--png", required=True)
    ap.add_argument("--iterations")
    ap.add_argument("--check", action="store_true")
    a = ap.parse_args()
    rows = [r for r in plotlib.read_csv(a.csv) if r["threads"] == "1"]
    sizes = sorted({int(r["pixels"]) for r in rows}, reverse=True)
    cell = {(int(r["pixels"]), r["algorithm"]): r for r in rows}
    iters = {}
    if a.iterations:
        for r in plotlib.read_csv(a.iterations):
            iters[r["algorithm"]] = float(r["mean"])

    print("# Experiment 5: computational cost (paper section 6.6, table 2)\n")
    print("Machine: " + open(a.machine).read().strip() + "\n")
    print("`aam25d-bench-fit`: synthetic models of the paper's size (n = 12 shape modes, m = 79 "
          "eigenfaces; the 2D baseline model has its own 2D shape modes), single-threaded, "
          "median over the repetitions of 10 iterations (7; --quick: 3); ratios to SFA in the "
          "same run. The paper's "
          "figures are MATLAB on a 3 GHz i7 at 68,970 pixels.\n")
    head = "| algorithm | " + " | ".join(
        "%d px: ms/it (x SFA)" % s for s in sizes) + " | paper MATLAB ms/it (x SFA) |"
    if iters:
        head += " mean iterations to converge (exp. 1) | ms to converge (%d px) |" % sizes[0]
    print(head)
    print("|---" * (head.count("|") - 1) + "|")
    for alg in ORDER:
        if (sizes[0], alg) not in cell:
            continue
        line = "| %s |" % plotlib.style(alg)[2]
        for s in sizes:
            r = cell[(s, alg)]
            line += " %.2f (x%.3f) |" % (float(r["ms_per_iteration"]), float(r["ratio_to_sfa"]))
        paper = float(cell[(sizes[0], alg)]["paper_ms"])
        line += (" %.0f (x%.3f) |" % (paper, paper / 1820.0)) if paper > 0 else " - |"
        if iters:
            it = iters.get(alg)
            ms = float(cell[(sizes[0], alg)]["ms_per_iteration"])
            line += (" %.1f | %.0f |" % (it, it * ms)) if it else " - | - |"
        print(line)
    print()
    for line in open(a.bench_log):
        if line.startswith(("ESFA / SFA", "target ESFA", "(start RMS")):
            print("    " + line.rstrip())
    print()

    fig, axes = plotlib.plt.subplots(1, 2, figsize=(10, 4), dpi=110)
    algs = [x for x in ORDER if (sizes[0], x) in cell]
    xs = range(len(algs))
    ours = [float(cell[(sizes[0], x)]["ratio_to_sfa"]) for x in algs]
    paper = [float(cell[(sizes[0], x)]["paper_ms"]) / 1820.0 for x in algs]
    axes[0].bar([x - 0.2 for x in xs], ours, 0.4, label="aam25d (C++), %d px" % sizes[0],
                color=[plotlib.style(x)[0] for x in algs])
    axes[0].bar([x + 0.2 for x in xs], [p if p > 0 else 0 for p in paper], 0.4,
                label="paper (MATLAB)", color="none", edgecolor="black", hatch="//")
    axes[0].set_xticks(list(xs))
    axes[0].set_xticklabels([plotlib.style(x)[2] for x in algs], rotation=45, ha="right")
    axes[0].set_ylabel("time per iteration / SFA's")
    axes[0].set_title("Relative cost per iteration (same run)")
    axes[0].grid(True, axis="y", alpha=0.3)
    axes[0].legend(fontsize=8)
    for s in sizes:
        axes[1].plot([plotlib.style(x)[2] for x in algs],
                     [float(cell[(s, x)]["ms_per_iteration"]) for x in algs], marker="o",
                     label="%d px" % s)
    axes[1].set_ylabel("ms per iteration, one thread")
    axes[1].set_title("Absolute cost per iteration")
    axes[1].tick_params(axis="x", rotation=45)
    axes[1].grid(True, alpha=0.3)
    axes[1].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(a.png)

    if a.check:
        missing = [x for x in ORDER if (sizes[0], x) not in cell]
        if missing:
            sys.exit("exp5 check failed: no benchmark row for " + ", ".join(missing))
        po = float(cell[(sizes[0], "po2d")]["ms_per_iteration"])
        cheapest = min(float(cell[(sizes[0], x)]["ms_per_iteration"]) for x in ORDER)
        if po > 1.5 * cheapest:
            sys.exit("exp5 check failed: PO 2D (%.2f ms) is not among the cheapest per iteration "
                     "(%.2f ms)" % (po, cheapest))
        sic = float(cell[(sizes[0], "sic2d")]["ms_per_iteration"])
        if not sic > po:
            sys.exit("exp5 check failed: SIC 2D (%.2f ms) should cost more than PO 2D (%.2f)"
                     % (sic, po))
        print("check: table complete; PO 2D %.2f ms within 1.5x of the cheapest (%.2f); "
              "SIC 2D %.2f > PO 2D" % (po, cheapest, sic))


if __name__ == "__main__":
    main()
