#!/usr/bin/env python3
"""Experiment 7 (issue 14) for scripts/eval/exp7_unseen.sh: unseen and seen IMM persons, MAP
priors on and off.

  exp7_unseen.py --gt DIR --out DIR [--models DIR] [--shared MODEL_JSON]
                 [--assert-better A:W,B:W,SET,MARGIN] SET:FOLD:ALG:PRIOR[:VARIANT]=FITDIR ...
      aam25d-fit outputs (FITDIR/*.json), or landmark files (FITDIR/*.pts: dlib's 68 points,
      FacemarkAAM's 58), against the IMM ground truth (NN-K?.dat, 'index x y', read as aam25d
      reads them) -> OUT/exp7_unseen.csv, OUT/summary.md (per set, algorithm, prior and variant:
      share within 7.5 px over the 58 points and over the 10 points shared with iBUG-68, median
      RMS, median time per image) and CED plots (share vs RMS threshold) OUT/exp7-ced-unseen.png,
      OUT/exp7-ced-seen.png, and per feature type where the fits hold more than grey
      (variants features-TYPE) OUT/exp7-ced-features-unseen.png, -seen.png. --shared:
      aam25d-inspect --json of an IMM model, whose ibug68_shared pairs (IMM index, iBUG-68
      index) pick the 10 points (68-point results are scored on those alone). --models: the
      folder of the fold models, whose build logs' chosen weights the summary lists.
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
LABEL = {"esfa": "ESFA", "sfa": "SFA", "sic2d": "SIC 2D", "po2d": "PO 2D", "dlib": "dlib 68",
         "opencv-aam": "FacemarkAAM"}
VARIANT = {"default": "default start, levels", "finest": "default start, finest level",
           "haar": "Viola-Jones start, levels", "haar-finest": "Viola-Jones start, finest level",
           "hog": "dlib HOG detector start, levels",
           "anchors": "default start, levels, dlib anchors 0.03",
           "per-sample": "default start, levels, per-sample noise",
           "uniform": "default start, levels, one noise variance",
           "-": "its own"}


def read_dat(path):
    return [(float(t[1]), float(t[2])) for t in (line.split() for line in open(path))
            if len(t) == 3]


def read_pts(path):
    lines = open(path).read().split("{")[1].split("}")[0].split()
    return [(float(lines[i]), float(lines[i + 1])) for i in range(0, len(lines) - 1, 2)]


def rms(a, b):
    return math.sqrt(sum((p[0] - q[0]) ** 2 + (p[1] - q[1]) ** 2 for p, q in zip(a, b)) / len(b))


def rms_shared(landmarks, truth, shared):
    """RMS over the shared points: a 58-point result by IMM index, a 68-point one by iBUG's."""
    if not shared or not landmarks:
        return ""
    column = 1 if len(landmarks) == 68 else 0
    if len(landmarks) != (68 if column else len(truth)):
        return ""
    return rms([landmarks[pair[column]] for pair in shared], [truth[pair[0]] for pair in shared])


def rows_of(spec, gt, shared):
    key, _, folder = spec.partition("=")
    fields = key.split(":")
    test_set, fold, alg, prior = fields[:4]
    variant = fields[4] if len(fields) > 4 else ("-" if prior == "-" else "default")
    out = []
    paths = sorted(glob.glob(os.path.join(folder, "*.json")))
    pts = not paths
    if pts:
        paths = sorted(glob.glob(os.path.join(folder, "*.pts")))
    for path in paths:
        stem = os.path.splitext(os.path.basename(path))[0]
        truth = read_dat(os.path.join(gt, stem + ".dat"))
        fit = {} if pts else json.load(open(path))
        landmarks = read_pts(path) if pts else (fit.get("landmarks") or [])
        out.append({"set": test_set, "fold": fold, "algorithm": alg, "prior": prior,
                    "variant": variant, "image": stem,
                    "rms_px": rms(landmarks, truth) if len(landmarks) == len(truth) else "",
                    "rms10_px": rms_shared(landmarks, truth, shared),
                    "status": fit.get("status", "landmarks" if pts else ""),
                    "seconds": fit.get("time_ms", 0) / 1000.0})
    if not out:
        sys.exit(f"no fits in {folder}")
    return out


def summarise(rows, images_of):
    """(set, algorithm, prior, variant) -> (n, share within over 58 points, over the 10 shared,
    median rms, median seconds); None where a result has no such points. A missing image
    (no face found) counts as a miss: the share is of all `images_of[set]` images."""
    groups = {}
    for r in rows:
        groups.setdefault((r["set"], r["algorithm"], r["prior"], r["variant"]), []).append(r)
    out = {}
    for key, g in groups.items():
        n = images_of[key[0]]

        def share(column):
            if all(r[column] == "" for r in g):
                return None
            return sum(r[column] != "" and r[column] < THRESHOLD_PX for r in g) / n

        errors = [r["rms_px"] if r["rms_px"] != "" else math.inf for r in g]
        errors += [math.inf] * (n - len(g))
        out[key] = (len(g), share("rms_px"), share("rms10_px"),
                    median(errors) if share("rms_px") is not None else None,
                    median([r["seconds"] for r in g]))
    return out


CED_THRESHOLDS = [0.25 * i for i in range(0, 61)]


def ced_line(ax, rows, alg, label, style, keep):
    """One CED curve: the share of `rows` (algorithm `alg`, `keep(row)`) within each threshold;
    a missing result counts as a miss."""
    import plotlib
    errors = [r["rms_px"] if r["rms_px"] != "" else math.inf for r in rows
              if r["algorithm"] == alg and keep(r)]
    share = [sum(e <= t for e in errors) / len(errors) for t in CED_THRESHOLDS]
    plotlib.line(ax, alg, CED_THRESHOLDS, share, linestyle=style, label=label)


def ced_figure(title, path, draw):
    import plotlib
    fig, ax = plotlib.figure(title, "landmark RMS threshold (px, 58 points)",
                             "share of images within")
    draw(ax)
    ax.axvline(THRESHOLD_PX, color="grey", linewidth=0.8)
    plotlib.save(fig, path)


def ced_plot(rows, test_set, path):
    rows = [r for r in rows if r["set"] == test_set]
    keys = sorted({(r["algorithm"], r["prior"], r["variant"]) for r in rows
                   if r["variant"] in ("default", "-") and r["rms_px"] != ""})

    def draw(ax):
        for alg, prior, variant in keys:
            style = "-" if prior in ("default", "-") else (":" if prior == "0" else "--")
            ced_line(ax, rows, alg, f"{LABEL.get(alg, alg)}, prior {prior}", style,
                     lambda r: r["prior"] == prior and r["variant"] == variant)
    ced_figure(f"IMM, {test_set} persons: cumulative error distribution", path, draw)


def feature_of(variant):
    """The feature type a variant's model holds: features-TYPE at all levels, grey for the
    default; None for other variants (other starts, the finest level alone, ...)."""
    if variant == "default":
        return "grey"
    if variant.startswith("features-") and not variant.endswith("-finest"):
        return variant[len("features-"):]
    return None


def ced_features_plot(rows, test_set, path):
    """Per algorithm at the default prior and levels, one curve per feature type (solid grey,
    dashed igo, dotted dsift); None when the set holds one feature type only."""
    rows = [r for r in rows if r["set"] == test_set and r["prior"] == "default"]
    keys = sorted({(r["algorithm"], feature_of(r["variant"])) for r in rows
                   if feature_of(r["variant"]) and r["rms_px"] != ""})
    if len({f for _, f in keys}) < 2:
        return None
    styles = {"grey": "-", "igo": "--", "dsift": ":"}

    def draw(ax):
        for alg, feature in keys:
            ced_line(ax, rows, alg, f"{LABEL.get(alg, alg)}, {feature}",
                     styles.get(feature, "-."), lambda r: feature_of(r["variant"]) == feature)
    ced_figure(f"IMM, {test_set} persons: feature types (default prior, levels)", path, draw)
    return path


def view_kind_table(rows):
    """Share within 7.5 px (58 points) per IMM image kind (the K of NN-K?: 1 frontal, 2 smile,
    3 and 4 turned, 5 spot light, 6 free expression), per set and algorithm at the default
    prior and levels, one row per feature type: where a feature type gains. [] for none."""
    groups = {}
    for r in rows:
        feature = feature_of(r["variant"])
        if r["prior"] != "default" or not feature or len(r["image"]) < 4:
            continue
        key = (r["set"], r["algorithm"], feature)
        groups.setdefault(key, {}).setdefault(r["image"][3], []).append(r["rms_px"])
    if not groups:
        return []
    kinds = sorted({k for g in groups.values() for k in g})
    lines = ["", "| set | algorithm | features | " + " | ".join(f"view {k}" for k in kinds) + " |",
             "|---|---|---|" + "---|" * len(kinds)]
    for (test_set, alg, feature), g in sorted(groups.items()):
        cells = []
        for k in kinds:
            e = g.get(k, [])
            cells.append(f"{100 * sum(x != '' and x < THRESHOLD_PX for x in e) / len(e):.0f} %"
                         if e else "-")
        lines.append(f"| {test_set} | {LABEL.get(alg, alg)} | {feature} | " + " | ".join(cells)
                     + " |")
    return lines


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
    shared_json = option(args, "--shared")
    shared = json.load(open(shared_json)).get("ibug68_shared", []) if shared_json else []
    asserts = []
    while "--assert-better" in args:
        asserts.append(option(args, "--assert-better"))
    rows = [r for spec in args for r in rows_of(spec, gt, shared)]
    images_of = {}
    for r in rows:
        images_of.setdefault(r["set"], set()).add(r["image"])
    images_of = {k: len(v) for k, v in images_of.items()}
    with open(os.path.join(out, "exp7_unseen.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
        w.writeheader()
        w.writerows(rows)
    table = summarise(rows, images_of)
    pct = lambda x: "-" if x is None else f"{100 * x:.1f} %"  # noqa: E731
    lines = [f"| set | algorithm | prior | start, levels | results | within 7.5 px (58 points) "
             f"| within 7.5 px ({len(shared)} shared points) | median RMS px | median s/image |",
             "|---|---|---|---|---|---|---|---|---|"]
    for (test_set, alg, prior, variant), (n, share, share10, med, sec) in sorted(table.items()):
        lines.append(f"| {test_set} | {LABEL.get(alg, alg)} | {prior} | "
                     f"{VARIANT.get(variant, variant)} | {n}/{images_of[test_set]} | {pct(share)} "
                     f"| {pct(share10)} | {'-' if med is None else f'{med:.2f}'} | "
                     f"{'-' if not sec else f'{sec:.3f}'} |")
    if models:
        weights = chosen_weights(models)
        if weights:
            lines += ["", "prior weights chosen by aam25d-build (model: weight): " +
                      ", ".join(f"{m}: {w}" for m, w in weights)]
    lines += view_kind_table(rows)
    open(os.path.join(out, "summary.md"), "w").write("\n".join(lines) + "\n")
    print("\n".join(lines))
    for test_set in sorted({r["set"] for r in rows}):
        ced_plot(rows, test_set, os.path.join(out, f"exp7-ced-{test_set}.png"))
        ced_features_plot(rows, test_set,
                          os.path.join(out, f"exp7-ced-features-{test_set}.png"))
    failed = False
    for a in asserts:
        first, second, test_set, margin = a.split(",")
        ka = (test_set,) + tuple(first.split(":")) + ("default",)
        kb = (test_set,) + tuple(second.split(":")) + ("default",)
        sa, sb = table[ka][1], table[kb][1]
        ok = sa >= sb + float(margin)
        print(f"{'ok' if ok else 'FAIL'}: {first} {100 * sa:.1f} % vs {second} {100 * sb:.1f} % "
              f"on {test_set} (margin {100 * float(margin):.0f} points)")
        failed |= not ok
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
