#!/usr/bin/env python3
"""Experiment 7 (issue 14) for scripts/eval/exp7_unseen.sh: unseen and seen IMM persons, MAP
priors on and off.

  exp7_unseen.py --gt DIR --out DIR [--models DIR] [--assert-better A:W,B:W,SET,MARGIN]
                 SET:FOLD:ALG:PRIOR=FITDIR ...
      aam25d-fit outputs (FITDIR/*.json) against the IMM ground truth (NN-K?.dat, 'index x y',
      read as aam25d reads them) -> OUT/exp7_unseen.csv, OUT/summary.md (per set, algorithm and
      prior: share within 7.5 px over the 58 points, median RMS, median time per image) and CED
      plots (share vs RMS threshold) OUT/exp7-ced-unseen.png, OUT/exp7-ced-seen.png. --models:
      the folder of the fold models, whose build logs' chosen weights the summary lists.
      --assert-better: ALG:PRIOR of A beats that of B on SET by at least MARGIN (a share); an
      assertion that fails prints FAIL and exits 1.
"""
import csv
import glob
import json
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from evalutil import median, option  # noqa: E402

THRESHOLD_PX = 7.5
LABEL = {"esfa": "ESFA", "sfa": "SFA", "sic2d": "SIC 2D", "po2d": "PO 2D"}


def read_dat(path):
    return [(float(t[1]), float(t[2])) for t in (line.split() for line in open(path))
            if len(t) == 3]


def rms(a, b):
    return math.sqrt(sum((p[0] - q[0]) ** 2 + (p[1] - q[1]) ** 2 for p, q in zip(a, b)) / len(b))


def rows_of(spec, gt):
    key, _, folder = spec.partition("=")
    test_set, fold, alg, prior = key.split(":")
    out = []
    for path in sorted(glob.glob(os.path.join(folder, "*.json"))):
        fit = json.load(open(path))
        stem = os.path.splitext(os.path.basename(path))[0]
        truth = read_dat(os.path.join(gt, stem + ".dat"))
        landmarks = fit.get("landmarks") or []
        out.append({"set": test_set, "fold": fold, "algorithm": alg, "prior": prior,
                    "image": stem,
                    "rms_px": rms(landmarks, truth) if len(landmarks) == len(truth) else "",
                    "status": fit.get("status", ""),
                    "seconds": fit.get("time_ms", 0) / 1000.0})
    if not out:
        sys.exit(f"no fits in {folder}")
    return out


def summarise(rows):
    """(set, algorithm, prior) -> (n, share within, median rms, median seconds)."""
    groups = {}
    for r in rows:
        groups.setdefault((r["set"], r["algorithm"], r["prior"]), []).append(r)
    out = {}
    for key, g in groups.items():
        errors = [r["rms_px"] if r["rms_px"] != "" else math.inf for r in g]
        out[key] = (len(g), sum(e < THRESHOLD_PX for e in errors) / len(g), median(errors),
                    median([r["seconds"] for r in g]))
    return out


def ced_plot(rows, test_set, path):
    import plotlib
    fig, ax = plotlib.figure(f"IMM, {test_set} persons: cumulative error distribution",
                             "landmark RMS threshold (px, 58 points)", "share of images within")
    thresholds = [0.25 * i for i in range(0, 61)]
    keys = sorted({(r["algorithm"], r["prior"]) for r in rows if r["set"] == test_set})
    for alg, prior in keys:
        errors = [r["rms_px"] if r["rms_px"] != "" else math.inf for r in rows
                  if r["set"] == test_set and r["algorithm"] == alg and r["prior"] == prior]
        share = [sum(e <= t for e in errors) / len(errors) for t in thresholds]
        style = "-" if prior == "default" else (":" if prior == "0" else "--")
        plotlib.line(ax, alg, thresholds, share, linestyle=style,
                     label=f"{LABEL.get(alg, alg)}, prior {prior}")
    ax.axvline(THRESHOLD_PX, color="grey", linewidth=0.8)
    plotlib.save(fig, path)


def chosen_weights(models):
    out = []
    for log in sorted(glob.glob(os.path.join(models, "..", "logs", "build25_*.log"))):
        for line in open(log):
            if line.startswith("prior weight:") and line[len("prior weight: "):][:1].isdigit():
                out.append((os.path.basename(log)[len("build25_"):-len(".log")],
                            line.split(",")[0].split(":")[1].strip()))
    return out


def main(args):
    gt = option(args, "--gt")
    out = option(args, "--out")
    models = option(args, "--models")
    asserts = []
    while "--assert-better" in args:
        asserts.append(option(args, "--assert-better"))
    rows = [r for spec in args for r in rows_of(spec, gt)]
    with open(os.path.join(out, "exp7_unseen.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
        w.writeheader()
        w.writerows(rows)
    table = summarise(rows)
    lines = ["| set | algorithm | prior | images | within 7.5 px | median RMS px | median s/image |",
             "|---|---|---|---|---|---|---|"]
    for (test_set, alg, prior), (n, share, med, sec) in sorted(table.items()):
        lines.append(f"| {test_set} | {LABEL.get(alg, alg)} | {prior} | {n} | {100 * share:.1f} % "
                     f"| {med:.2f} | {sec:.3f} |")
    if models:
        weights = chosen_weights(models)
        if weights:
            lines += ["", "prior weights chosen by aam25d-build (model: weight): " +
                      ", ".join(f"{m}: {w}" for m, w in weights)]
    open(os.path.join(out, "summary.md"), "w").write("\n".join(lines) + "\n")
    print("\n".join(lines))
    for test_set in sorted({r["set"] for r in rows}):
        ced_plot(rows, test_set, os.path.join(out, f"exp7-ced-{test_set}.png"))
    failed = False
    for a in asserts:
        first, second, test_set, margin = a.split(",")
        ka = (test_set,) + tuple(first.split(":"))
        kb = (test_set,) + tuple(second.split(":"))
        sa, sb = table[ka][1], table[kb][1]
        ok = sa >= sb + float(margin)
        print(f"{'ok' if ok else 'FAIL'}: {first} {100 * sa:.1f} % vs {second} {100 * sb:.1f} % "
              f"on {test_set} (margin {100 * float(margin):.0f} points)")
        failed |= not ok
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
