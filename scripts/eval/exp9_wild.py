#!/usr/bin/env python3
"""Experiment 9 (issue 39) for scripts/eval/exp9_wild.sh: faces in the wild, scored by the 300-W
convention.

  exp9_wild.py --gt DIR --out DIR [--assert-auc SPEC,MIN] [--assert-better A,B,MARGIN]
               HELDOUT:METHOD:VARIANT=FITDIR ...
      Fitted landmarks (FITDIR/STEM.pts: aam25d-fit's or aam25d-landmark's, 68 iBUG points;
      FITDIR/STEM.json when present gives the status, the time and the fitted yaw) against the
      ground truth GT/STEM.pts of every test image the spec's folder lists in FITDIR/images.txt
      (one stem per line; an image without a fit counts as a failure).
      NME: mean point distance over the outer-eye-corner distance (iBUG 36 and 45, 0-based);
      AUC@0.08: the area under the cumulative error curve up to NME 0.08, over 0.08; failure:
      NME > 0.08 or no fit. Writes OUT/exp9_wild.csv (heldout,method,variant,image,nme,status,
      seconds,yaw_deg), OUT/summary.md (per held-out collection and spec: images, AUC, failure
      share, median NME, median seconds; per |yaw| range by the fitted 2.5D pose where a spec
      has one; every spec binned by the image's 2.5D yaw) and OUT/exp9-ced-HELDOUT.png.
      --assert-auc SPEC,MIN: the AUC of METHOD:VARIANT over all held-out images is at least
      MIN; --assert-better A,B,MARGIN: the AUC of spec A exceeds that of B by MARGIN (may be
      negative). A failed assertion prints FAIL and exits 1.
"""
import csv
import json
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from evalutil import median, option, read_pts  # noqa: E402

LIMIT = 0.08
YAW_RANGES = [("|yaw| < 15", 0, 15), ("15-30", 15, 30), ("> 30", 30, 181)]


def nme(fit, truth):
    """300-W normalised mean error: the inter-ocular distance of the outer eye corners."""
    ocular = math.dist(truth[36], truth[45])
    return sum(math.dist(p, q) for p, q in zip(fit, truth)) / len(truth) / ocular


def auc(errors):
    """Area under the CED curve on [0, LIMIT] over LIMIT: the integral of the share of errors
    <= x is the mean of max(0, LIMIT - e) (a failure adds nothing)."""
    if not errors:
        return float("nan")
    return sum(max(0.0, LIMIT - e) for e in errors) / len(errors) / LIMIT


def read_fit(folder, stem):
    """(landmarks or None, status, seconds, yaw or None) of one image's fit."""
    pts, js = os.path.join(folder, stem + ".pts"), os.path.join(folder, stem + ".json")
    status, seconds, yaw = "fitted", "", None
    if os.path.exists(js):
        d = json.load(open(js))
        status = d.get("status", status)
        seconds = d.get("time_ms", 0) / 1000.0
        pose = d.get("pose") or {}
        if isinstance(pose, dict) and "yaw_deg" in pose:
            yaw = pose["yaw_deg"]
    if not os.path.exists(pts) or status in ("no_face", "diverged"):
        return None, status if os.path.exists(js) else "no_fit", seconds, yaw
    points = read_pts(pts)
    return (points if len(points) == 68 else None), status, seconds, yaw


def score(args):
    gt, out = option(args, "--gt"), option(args, "--out")
    asserts_auc, asserts_better = [], []
    while "--assert-auc" in args:
        asserts_auc.append(option(args, "--assert-auc"))
    while "--assert-better" in args:
        asserts_better.append(option(args, "--assert-better"))
    rows = []
    for spec in args:
        key, folder = spec.split("=", 1)
        heldout, method, variant = key.split(":")
        stems = [s.strip() for s in open(os.path.join(folder, "images.txt")) if s.strip()]
        for stem in stems:
            truth = read_pts(os.path.join(gt, stem + ".pts"))
            points, status, seconds, yaw = read_fit(folder, stem)
            error = nme(points, truth) if points else float("inf")
            rows.append(dict(heldout=heldout, method=method, variant=variant, image=stem,
                             nme=error, status=status, seconds=seconds, yaw_deg=yaw))
    with open(os.path.join(out, "exp9_wild.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0].keys()) if rows else ["image"])
        w.writeheader()
        for r in rows:
            w.writerow({**r, "nme": "inf" if math.isinf(r["nme"]) else "%.5f" % r["nme"]})
    groups = {}
    for r in rows:
        groups.setdefault((r["heldout"], r["method"], r["variant"]), []).append(r)
        groups.setdefault(("all", r["method"], r["variant"]), []).append(r)
    lines = ["# Experiment 9: faces in the wild (leave one collection out)", "",
             "NME over the outer-eye-corner distance; AUC@%.2f; failure: NME > %.2f or no fit."
             % (LIMIT, LIMIT), "",
             "| held out | method | variant | images | AUC@0.08 | failures | median NME | "
             "median s |", "|---|---|---|---|---|---|---|---|"]
    summary = {}
    for key in sorted(groups):
        g = groups[key]
        errors = [r["nme"] for r in g]
        fails = sum(1 for e in errors if e > LIMIT) / len(errors)
        secs = [r["seconds"] for r in g if r["seconds"] != ""]
        a = auc(errors)
        summary[key] = a
        lines.append("| %s | %s | %s | %d | %.3f | %.1f %% | %.4f | %s |" % (
            key[0], key[1], key[2], len(g), a, 100 * fails, median(errors),
            "%.3f" % median(secs) if secs else "-"))
    # Each image's yaw: its 2.5D default fit's where there is one, else any 2.5D fit's; every
    # row (dlib's and the 2D AAM's too, which have no pose) is binned by it.
    yaw_of = {}
    for r in sorted(rows, key=lambda r: r["variant"] != "default"):
        if r["yaw_deg"] is not None:
            yaw_of.setdefault((r["heldout"], r["image"]), r["yaw_deg"])
    if yaw_of:
        lines += ["", "By |yaw| of the image's fitted 2.5D pose (all held-out images):", "",
                  "| method | variant | " + " | ".join(n for n, _, _ in YAW_RANGES) + " |",
                  "|---|---|" + "---|" * len(YAW_RANGES)]
        for key, g in sorted((k, g) for k, g in groups.items() if k[0] == "all"):
            cells = []
            for _, lo, hi in YAW_RANGES:
                e = [r["nme"] for r in g if (r["heldout"], r["image"]) in yaw_of and
                     lo <= abs(yaw_of[(r["heldout"], r["image"])]) < hi]
                cells.append("AUC %.3f (%d)" % (auc(e), len(e)) if e else "-")
            lines.append("| %s | %s | %s |" % (key[1], key[2], " | ".join(cells)))
    open(os.path.join(out, "summary.md"), "w").write("\n".join(lines) + "\n")
    print("\n".join(lines))
    plot(groups, out)
    failed = False
    for a in asserts_auc:
        spec, least = a.rsplit(",", 1)
        method, variant = spec.split(":")
        got = summary.get(("all", method, variant), float("nan"))
        ok = got >= float(least)
        failed |= not ok
        print("%s: AUC of %s %.3f >= %s" % ("ok" if ok else "FAIL", spec, got, least))
    for a in asserts_better:
        first, second, margin = a.split(",")
        ka, kb = (("all",) + tuple(s.split(":")) for s in (first, second))
        got = summary.get(ka, float("nan")) - summary.get(kb, float("nan"))
        ok = got >= float(margin)
        failed |= not ok
        print("%s: AUC of %s minus %s = %.3f >= %s" % ("ok" if ok else "FAIL", first, second,
                                                       got, margin))
    return 1 if failed else 0


def plot(groups, out):
    try:
        from plotlib import figure, save
    except ImportError:
        return
    for heldout in sorted({k[0] for k in groups}):
        fig, ax = figure("CED, held out: %s" % heldout, "NME (outer eye corners)",
                         "share of images")
        for key in sorted(k for k in groups if k[0] == heldout):
            e = sorted(r["nme"] for r in groups[key])
            xs = [x / 1000.0 for x in range(0, 81)]
            ys = [sum(1 for v in e if v <= x) / len(e) for x in xs]
            ax.plot(xs, ys, label="%s %s (AUC %.3f)" % (key[1], key[2], auc(e)))
        save(fig, os.path.join(out, "exp9-ced-%s.png" % heldout))


if __name__ == "__main__":
    sys.exit(score(sys.argv[1:]))
