#!/usr/bin/env python3
"""Experiment 2 (paper section 6.2, figure 10) for scripts/eval/exp2_imm.sh.

  csv --gt DIR -o CSV [--merge OPENCV_CSV] ALG:FRACTION:LAST=FITDIR ...
      aam25d-fit outputs (FITDIR/*.json) against the IMM ground truth beside the images
      (NN-K?.dat, 'index x y', read as aam25d reads them: no offset) -> CSV rows
      algorithm,fraction,test_set,image,rms_px,status,iterations,seconds; test_set "all" for
      every fit and "unseen" again for the persons after LAST (not in the model). rms_px is
      empty when no face was found (such an image counts as a miss). --merge adds the rows of
      another CSV with the same columns (OpenCV FacemarkAAM) whose fraction is one of these.
  report --csv CSV --out DIR [--machine FILE] [--iterations N] [--quick 0|1]
         [--assert-at-least ALG,FRACTION,SET,SHARE] [--assert-better A,B,FRACTION,SET,MARGIN]
      figure-10 style cumulative curves (exp2-imm-all.png: a-d, exp2-imm-unseen.png: e-g) and
      summary.md; SET is all, unseen or seen (the all-set rows of the training persons).
      An assertion that does not hold prints FAIL and exits 1.
"""
import csv
import glob
import math
import os
import statistics
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from evalutil import option  # noqa: E402

THRESHOLD_PX = 7.5
COLUMNS = ["algorithm", "fraction", "test_set", "image", "rms_px", "status", "iterations",
           "seconds"]
ORDER = ["po2d", "sic2d", "po2d3d", "sic2d3d", "nfa", "enfa", "sfa", "esfa", "opencv-aam"]
LABEL = {"po2d": "PO 2D", "sic2d": "SIC 2D", "po2d3d": "PO 2D+3D", "sic2d3d": "SIC 2D+3D",
         "nfa": "NFA", "enfa": "ENFA", "sfa": "SFA", "esfa": "ESFA", "opencv-aam": "FacemarkAAM"}
# Figure 10's table (IMM, 240 images of 40 persons, test = the full set), share within 7.5 px.
PAPER = {
    "100": {"po2d": 28.7, "sic2d": 56.2, "po2d3d": 65.4, "sic2d3d": 78.3, "nfa": 76.2,
            "enfa": 84.6, "sfa": 81.2, "esfa": 86.7},
    "75": {"po2d": 27.1, "sic2d": 50.4, "po2d3d": 58.3, "sic2d3d": 71.2, "nfa": 68.8,
           "enfa": 77.9, "sfa": 73.8, "esfa": 81.7},
    "50": {"po2d": 23.8, "sic2d": 39.6, "po2d3d": 51.7, "sic2d3d": 67.1, "nfa": 64.2,
           "enfa": 70.4, "sfa": 68.3, "esfa": 74.2},
    "25": {"po2d": 13.6, "sic2d": 23.3, "po2d3d": 39.6, "sic2d3d": 59.2, "nfa": 56.2,
           "enfa": 63.7, "sfa": 61.7, "esfa": 67.1},
}
LAST_PERSON = {"100": 30, "75": 23, "50": 15, "25": 8, "17": 5}
PANEL = {("all", "100"): "a", ("all", "75"): "b", ("all", "50"): "c", ("all", "25"): "d",
         ("unseen", "75"): "e", ("unseen", "50"): "f", ("unseen", "25"): "g"}


def options(args, name):
    out = []
    while name in args:
        out.append(option(args, name))
    return out


# ------------------------------------------------------------------------------------------
# csv: the logic of scripts/eval_fit_summary.py imm (RMS over the 58 points vs the .dat)


def read_dat(path):
    """IMM 'index x y' lines, read as aam25d reads them (no offset)."""
    pts = []
    for line in open(path):
        t = line.split()
        if len(t) == 3:
            pts.append((float(t[1]), float(t[2])))
    return pts


def rms2d(a, b):
    return math.sqrt(sum((p[0] - q[0]) ** 2 + (p[1] - q[1]) ** 2 for p, q in zip(a, b)) /
                     len(b))


def cmd_csv(args):
    import json
    gt_dir = option(args, "--gt")
    out = option(args, "-o")
    merge = option(args, "--merge")
    rows, fractions = [], []
    for a in args:
        spec, _, d = a.partition("=")
        alg, frac, last = spec.split(":")
        fractions.append(frac)
        fits = sorted(glob.glob(os.path.join(d, "*.json")))
        if not fits:
            raise SystemExit("%s: no fit outputs" % d)
        all_rows, unseen = [], []
        for path in fits:
            r = json.load(open(path))
            image = os.path.basename(r["image"])
            stem = os.path.splitext(image)[0]
            gt = read_dat(os.path.join(gt_dir, stem + ".dat"))
            rms = ""
            if r["status"] != "no_face":
                lm = r["landmarks"]
                if len(lm) != len(gt):
                    raise SystemExit("%s: %d landmarks in the fit, %d in the ground truth" %
                                     (path, len(lm), len(gt)))
                rms = "%.3f" % rms2d(lm, gt)
            row = [alg, frac, "all", image, rms, r["status"], str(r["iterations"]),
                   "%.4f" % (r["time_ms"] / 1000.0)]
            all_rows.append(row)
            if int(stem[:2]) > int(last):
                unseen.append([alg, frac, "unseen"] + row[3:])
        rows += all_rows + unseen
    if merge:
        with open(merge, newline="") as f:
            merged = [r for r in csv.DictReader(f) if r["fraction"] in fractions]
        rows += [[r[c] for c in COLUMNS] for r in merged]
        print("merged %d rows of %s" % (len(merged), merge))
    tmp = out + ".tmp"
    with open(tmp, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(COLUMNS)
        w.writerows(rows)
    os.replace(tmp, out)
    print("wrote %d rows to %s" % (len(rows), out))


# ------------------------------------------------------------------------------------------
# report


def groups_of(rows):
    """(fraction, set, algorithm) -> rows; set "seen" = all-set rows of the training persons."""
    g = {}
    for r in rows:
        g.setdefault((r["fraction"], r["test_set"], r["algorithm"]), []).append(r)
        if r["test_set"] == "all":
            last = LAST_PERSON.get(r["fraction"], 30)
            # "seen" only where it differs from "all" (a split with unseen persons).
            if last < 30 and int(r["image"][:2]) <= last:
                g.setdefault((r["fraction"], "seen", r["algorithm"]), []).append(r)
    return g


def rms_values(g):
    return [float(r["rms_px"]) if r["rms_px"] else float("inf") for r in g]


def share(g):
    return sum(1 for x in rms_values(g) if x <= THRESHOLD_PX) / len(g) if g else float("nan")


def stats(g):
    rms = rms_values(g)
    fitted = [r for r in g if r["rms_px"]]
    statuses = {}
    for r in g:
        statuses[r["status"]] = statuses.get(r["status"], 0) + 1
    return {
        "n": len(g),
        "within": sum(1 for x in rms if x <= THRESHOLD_PX),
        "share": share(g),
        "median": statistics.median(rms) if rms else float("nan"),
        "iterations": statistics.mean(float(r["iterations"]) for r in fitted) if fitted
        else float("nan"),
        "ms": 1000.0 * statistics.mean(float(r["seconds"]) for r in fitted) if fitted
        else float("nan"),
        "statuses": ", ".join("%s %d" % kv for kv in sorted(statuses.items())),
    }


def algos_in(groups):
    present = {k[2] for k in groups}
    return [a for a in ORDER if a in present] + sorted(present - set(ORDER))


def fractions_in(groups):
    return sorted({k[0] for k in groups}, key=lambda f: -int(f))


def fmt(x, digits=1):
    return "-" if x is None or (isinstance(x, float) and (math.isnan(x) or math.isinf(x))) \
        else "%.*f" % (digits, x)


def plot(groups, fractions, algos, test_set, path, quick):
    import plotlib
    panels = [f for f in fractions if any((f, test_set, a) in groups for a in algos)]
    if not panels:
        return False
    cols = 2 if len(panels) == 4 else len(panels)
    rows_n = 2 if len(panels) == 4 else 1
    fig, axes = plotlib.plt.subplots(rows_n, cols, figsize=(5.0 * cols, 3.9 * rows_n), dpi=90,
                                     squeeze=False)
    xs = [0.25 * i for i in range(0, 81)]
    for ax, f in zip([a for row in axes for a in row], panels):
        for a in algos:
            g = groups.get((f, test_set, a))
            if not g:
                continue
            rms = rms_values(g)
            ys = [100.0 * sum(1 for v in rms if v <= x) / len(g) for x in xs]
            colour, _, label = plotlib.style(a)
            ax.plot(xs, ys, color=colour, linewidth=1.5,
                    linestyle="--" if a == "opencv-aam" else "-", label=label)
        ax.axvline(THRESHOLD_PX, color="#888888", linestyle=":", linewidth=1.2)
        # The paper's table (figure 10, test all): its value at 7.5 px, one marker per algorithm.
        if test_set == "all":
            for a in algos:
                p = PAPER.get(f, {}).get(a)
                if p is not None:
                    colour, _, _ = plotlib.style(a)
                    ax.plot([THRESHOLD_PX], [p], marker="x", markersize=8, markeredgewidth=2,
                            color=colour, linestyle="none")
            ax.plot([], [], marker="x", color="#444444", linestyle="none",
                    label="paper at 7.5 px")
        n = max(len(groups.get((f, test_set, a), [])) for a in algos)
        letter = PANEL.get((test_set, f))
        what = "all %d images" % n if test_set == "all" else "unseen %d images" % n
        ax.set_title("%sTrain %s %%, test %s" % ("(%s) " % letter if letter and not quick else
                                                 "", f, what), fontsize=10)
        ax.set_xlabel("point RMS (px)")
        ax.set_ylabel("images (%)")
        ax.set_xlim(0, 20)
        ax.set_ylim(0, 100)
        ax.grid(True, alpha=0.3)
    for ax in [a for row in axes for a in row][len(panels):]:
        ax.axis("off")
    plotlib.save(fig, path)
    return True


def cmd_report(args):
    path = option(args, "--csv")
    out = option(args, "--out")
    machine_file = option(args, "--machine")
    iterations = option(args, "--iterations", "?")
    quick = option(args, "--quick", "0") == "1"
    at_least = options(args, "--assert-at-least")
    better = options(args, "--assert-better")
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    groups = groups_of(rows)
    algos = algos_in(groups)
    fractions = fractions_in(groups)
    machine = open(machine_file).read().strip() if machine_file else ""

    L = ["# Experiment 2: fitting on IMM with a part of the persons in training%s" %
         (" (quick)" if quick else ""), ""]
    L.append("Detector start, --max-iterations %s for every algorithm. Share = images whose "
             "58-point RMS is <= 7.5 px among all test images (no face counts as a miss); median "
             "RMS over all test images (no face = infinite); mean iterations and ms per fit over "
             "the fitted images." % iterations)
    L.append("")
    # Table beside the paper's: one row per fraction (test all), "ours (paper)".
    L.append("## Within 7.5 px, test all (ours / paper, percentage points)")
    L.append("")
    L.append("| train | " + " | ".join(LABEL.get(a, a) for a in algos) + " |")
    L.append("|---|" + "---|" * len(algos))
    for f in fractions:
        cells = []
        for a in algos:
            g = groups.get((f, "all", a))
            p = PAPER.get(f, {}).get(a)
            s = fmt(100 * share(g)) if g else "-"
            cells.append("%s / %s" % (s, fmt(p)) if p is not None else s)
        L.append("| %s %% | %s |" % (f, " | ".join(cells)))
    L.append("")
    if any(k[1] == "unseen" for k in groups):
        L.append("## Within 7.5 px, unseen persons only (figure 10 e-g; the paper gives no "
                 "numbers)")
        L.append("")
        L.append("| train | images | " + " | ".join(LABEL.get(a, a) for a in algos) + " |")
        L.append("|---|---|" + "---|" * len(algos))
        for f in fractions:
            gs = [groups.get((f, "unseen", a)) for a in algos]
            if not any(gs):
                continue
            n = max(len(g) for g in gs if g)
            L.append("| %s %% | %d | %s |" % (f, n, " | ".join(
                fmt(100 * share(g)) if g else "-" for g in gs)))
        L.append("")
    # Ranking per split and test set.
    L.append("## Ranking (by share within 7.5 px; ties by median RMS)")
    L.append("")
    for ts in ("all", "unseen", "seen"):
        for f in fractions:
            present = [a for a in algos if (f, ts, a) in groups]
            if not present:
                continue
            ranked = sorted(present, key=lambda a: (-share(groups[(f, ts, a)]),
                                                    stats(groups[(f, ts, a)])["median"]))
            L.append("- %s %%, test %s: %s" % (f, ts, " > ".join(
                "%s %s" % (LABEL.get(a, a), fmt(100 * share(groups[(f, ts, a)])))
                for a in ranked)))
    L.append("")
    L.append("## Per split and algorithm")
    L.append("")
    L.append("| train | test set | algorithm | images | within 7.5 px | paper | median RMS px | "
             "mean iterations | ms per fit | statuses |")
    L.append("|---|---|---|---|---|---|---|---|---|---|")
    for f in fractions:
        for ts in ("all", "unseen", "seen"):
            for a in algos:
                g = groups.get((f, ts, a))
                if not g:
                    continue
                s = stats(g)
                p = PAPER.get(f, {}).get(a) if ts == "all" else None
                L.append("| %s %% | %s | %s | %d | %s %% (%d) | %s | %s | %s | %s | %s |" % (
                    f, ts, LABEL.get(a, a), s["n"], fmt(100 * s["share"]), s["within"],
                    fmt(p), fmt(s["median"], 2), fmt(s["iterations"]), fmt(s["ms"], 0),
                    s["statuses"]))
    L.append("")
    L.append("opencv-aam rows (when present) come from scripts/eval/opencv_aam_imm.sh: "
             "FacemarkAAM, 50 iterations always, seconds = the fitConfig call.")
    L.append("")
    L.append("![test all](exp2-imm-all.png)")
    if plot(groups, fractions, algos, "unseen", os.path.join(out, "exp2-imm-unseen.png"),
            quick):
        L.append("![test unseen](exp2-imm-unseen.png)")
    plot(groups, fractions, algos, "all", os.path.join(out, "exp2-imm-all.png"), quick)
    L.append("")
    L.append("Machine: %s" % machine)

    failures, checks = [], []
    for spec in at_least:
        a, f, ts, lo = spec.split(",")
        g = groups.get((f, ts, a))
        v = share(g) if g else float("nan")
        ok = g and v >= float(lo)
        checks.append("%s %s %% %s: %.1f %% within 7.5 px (bound >= %.1f %%) %s" % (
            LABEL.get(a, a), f, ts, 100 * v, 100 * float(lo), "ok" if ok else "FAIL"))
        if not ok:
            failures.append(checks[-1])
    for spec in better:
        a, b, f, ts, margin = spec.split(",")
        ga, gb = groups.get((f, ts, a)), groups.get((f, ts, b))
        va = share(ga) if ga else float("nan")
        vb = share(gb) if gb else float("nan")
        ok = ga and gb and va - vb >= float(margin)
        checks.append("%s %.1f %% vs %s %.1f %% (%s %% %s): lead %.1f points (bound >= %.1f) %s"
                      % (LABEL.get(a, a), 100 * va, LABEL.get(b, b), 100 * vb, f, ts,
                         100 * (va - vb), 100 * float(margin), "ok" if ok else "FAIL"))
        if not ok:
            failures.append(checks[-1])
    if checks:
        L.append("")
        L.append("## Quick-run assertions")
        L.append("")
        L += ["- " + c for c in checks]
    text = "\n".join(L) + "\n"
    with open(os.path.join(out, "summary.md"), "w") as fh:
        fh.write(text)
    print(text)
    if failures:
        for msg in failures:
            print("FAIL: " + msg, file=sys.stderr)
        sys.exit(1)


def main():
    if len(sys.argv) < 2 or sys.argv[1] not in ("csv", "report"):
        print(__doc__, file=sys.stderr)
        sys.exit(2)
    {"csv": cmd_csv, "report": cmd_report}[sys.argv[1]](sys.argv[2:])


if __name__ == "__main__":
    main()
