#!/usr/bin/env python3
"""Experiment 4 (3D shape recovery, the paper's section 6.4 / table 1): tables, CSV and plots.

  collect-synthetic --truth TRUTH.json --out ROWS.csv DIR
      the fits DIR/fit_ALG_INIT/*.json of synthetic camera-1 images against the generator's
      exact 3D landmarks (truth.json landmarks3d_cam1, mm) and exact 2D projections; all 68.
  collect-utwente --rig RIG.yml --lm DIR --out ROWS.csv FOLD_DIR...
      the fits FOLD/fit_ALG_INIT/*.json of held-out UTwente camera-1 images against the stereo
      triangulation of the same frame's dlib landmarks (all cameras that hold the frame); 3D
      over the inner 51 points, 2D RMS over all 68 against dlib in the fitted image.
  report --out DIR [--quick 0|1] [--models F] [--machine F] [--timings F]
         [--max-synthetic-centred MM] [--max-synthetic-abs MM] [--max-utwente-centred MM]
         [--max-utwente-rms2d PX] ROWS.csv...
      shape3d.csv (all rows), summary.md, exp4-*.png; with --max-* bounds, checks the mean
      over the ESFA/ERSFA fits (synthetic: landmark start; UTwente: detector start) and exits
      1 when one is exceeded or one of those fits found no face.

Eq. 50: e = sqrt(1/v sum_i |s_i - s_gt,i|^2) in the camera-1 frame, no alignment. "centred":
both shapes' centroids (over the same points) moved to the origin. "centred+scaled": the fitted
shape also scaled to the reference's centroid size.
"""
import csv
import glob
import json
import math
import os
import re
import statistics
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from evalutil import option, mean, std, read_pts, rms2d, run_subcommand  # noqa: E402

IBUG_INNER = list(range(17, 68))  # iBUG points 18-68: everything but the jaw line (1-17)
ALL68 = list(range(68))
ALG_ORDER = ["esfa", "sfa", "enfa", "nfa", "ersfa", "rsfa", "ernfa", "rnfa", "po2d", "sic2d"]
FIELDS = ["set", "subject", "image", "fold", "algorithm", "init", "points", "err3d_mm",
          "err3d_centred_mm", "err3d_centred_scaled_mm", "err3d_all68_mm", "size_ratio",
          "depth_offset_mm", "rms2d_px", "rms2d_inner_px", "status", "iterations", "time_ms"]
PAPER_TABLE1 = (4.99, 0.83)  # BU-4DFE, ESFA, overall mean and std of eq. 50, mm


# ------------------------------------------------------------------------------------------
# small helpers


def fmt(x, digits=2):
    if x is None or x == "" or (isinstance(x, float) and math.isnan(x)):
        return "-"
    return "%.*f" % (digits, float(x))


def rms3d(a, b, idx):
    return math.sqrt(sum(sum((a[i][k] - b[i][k]) ** 2 for k in range(3)) for i in idx) /
                     len(idx))


def centred(a, idx):
    c = [mean([a[i][k] for i in idx]) for k in range(3)]
    return [[p[k] - c[k] for k in range(3)] for p in a], c


def size(a, idx):
    """Centroid size (RMS distance from the origin) of already centred points."""
    return math.sqrt(sum(sum(a[i][k] ** 2 for k in range(3)) for i in idx) / len(idx))


def shape_errors(S, T, idx):
    """Eq. 50 and its centred / centred+scaled variants of fitted S against reference T."""
    Sc, cs = centred(S, idx)
    Tc, ct = centred(T, idx)
    ratio = size(Sc, idx) / size(Tc, idx)
    Ss = [[x / ratio for x in p] for p in Sc]
    return {
        "err3d_mm": rms3d(S, T, idx),
        "err3d_centred_mm": rms3d(Sc, Tc, idx),
        "err3d_centred_scaled_mm": rms3d(Ss, Tc, idx),
        "err3d_all68_mm": rms3d(S, T, ALL68),
        "size_ratio": ratio,
        "depth_offset_mm": cs[2] - ct[2],
    }


def fit_dirs(root):
    """ROOT/fit_ALG_INIT -> [(alg, init, dir)]."""
    out = []
    for d in sorted(glob.glob(os.path.join(root, "fit_*_*"))):
        _, alg, init = os.path.basename(d).split("_", 2)
        out.append((alg, init, d))
    return out


def load_fits(d):
    return [json.load(open(p)) for p in sorted(glob.glob(os.path.join(d, "*.json")))]


def base_row(r, set_name, subject, alg, init, fold=""):
    return {"set": set_name, "subject": subject, "fold": fold, "algorithm": alg, "init": init,
            "image": os.path.basename(r["image"]), "status": r["status"],
            "iterations": r.get("iterations", ""), "time_ms": "%.1f" % r["time_ms"]}


def write_rows(path, rows, fields=None):
    """Rows as CSV (floats to 4 decimals), written atomically; columns FIELDS by default."""
    tmp = path + ".tmp"
    with open(tmp, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=fields or FIELDS)
        w.writeheader()
        for r in rows:
            w.writerow({k: ("%.4f" % v if isinstance(v, float) else v) for k, v in r.items()})
    os.replace(tmp, path)


# ------------------------------------------------------------------------------------------
# synthetic


def cmd_collect_synthetic(args):
    truth_path = option(args, "--truth")
    out = option(args, "--out")
    (root,) = args
    truth = json.load(open(truth_path))
    faces = {f["name"]: f for f in truth["faces"]}
    rows = []
    for alg, init, d in fit_dirs(root):
        for r in load_fits(d):
            name = os.path.splitext(os.path.basename(r["image"]))[0]
            f = faces[name]
            row = base_row(r, "synthetic", name, alg, init)
            row["points"] = "all68"
            if r["status"] != "no_face":
                T = f["landmarks3d_cam1"]
                row.update(shape_errors(r["shape_camera_mm"], T, ALL68))
                row["rms2d_px"] = rms2d(r["landmarks"], f["landmarks2d"][0])
                row["rms2d_inner_px"] = rms2d(r["landmarks"], f["landmarks2d"][0], IBUG_INNER)
            rows.append(row)
    if not rows:
        raise SystemExit("collect-synthetic: no fits under %s" % root)
    write_rows(out, rows)
    print("collect-synthetic: %d fits -> %s" % (len(rows), out))


# ------------------------------------------------------------------------------------------
# UTwente: rig, undistortion, triangulation (as scripts/eval_fit_summary.py did)


def read_rig(path):
    text = open(path).read()
    mats = {}
    for m in re.finditer(r"(\w+): !!opencv-matrix\s*rows: (\d+)\s*cols: (\d+)\s*dt: \w\s*"
                         r"data: \[([^\]]*)\]", text):
        vals = [float(v) for v in m.group(4).replace(",", " ").split()]
        rows, cols = int(m.group(2)), int(m.group(3))
        mats[m.group(1)] = [vals[r * cols:(r + 1) * cols] for r in range(rows)]
    n = int(re.search(r"num_cameras: (\d+)", text).group(1))
    cams = []
    for i in range(1, n + 1):
        K = mats["K%d" % i]
        D = (mats["D%d" % i][0] + [0.0] * 5)[:5] if "D%d" % i in mats else [0.0] * 5
        R = mats["R%d" % i]
        T = [row[0] for row in mats["T%d" % i]]
        cams.append({"K": K, "D": D, "R": R, "T": T})
    return cams


def distort(D, x, y):
    k1, k2, p1, p2, k3 = D
    r2 = x * x + y * y
    radial = 1 + k1 * r2 + k2 * r2 * r2 + k3 * r2 * r2 * r2
    return (x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x),
            y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y)


def undistort_pixel(cam, u, v):
    """Pixel -> undistorted normalised coordinates (OpenCV's model, Newton iterations)."""
    K, D = cam["K"], cam["D"]
    fx, fy, cx, cy, s = K[0][0], K[1][1], K[0][2], K[1][2], K[0][1]
    yd = (v - cy) / fy
    xd = (u - cx - s * yd) / fx
    x, y = xd, yd
    for _ in range(50):
        dx, dy = distort(D, x, y)
        ex, ey = dx - xd, dy - yd
        if ex * ex + ey * ey < 1e-24:
            break
        h = 1e-7
        a, c = [(distort(D, x + h, y)[k] - dx) / h for k in (0, 1)]
        b, d = [(distort(D, x, y + h)[k] - dy) / h for k in (0, 1)]
        det = a * d - b * c
        x -= (d * ex - b * ey) / det
        y -= (-c * ex + a * ey) / det
    return x, y


def to_cam(cam, X):
    R, T = cam["R"], cam["T"]
    return [sum(R[r][k] * X[k] for k in range(3)) + T[r] for r in range(3)]


def project(cam, X):
    Xc = to_cam(cam, X)
    x, y = distort(cam["D"], Xc[0] / Xc[2], Xc[1] / Xc[2])
    K = cam["K"]
    return (K[0][0] * x + K[0][1] * y + K[0][2], K[1][1] * y + K[1][2])


def solve3(A, b):
    M = [A[r][:] + [b[r]] for r in range(3)]
    for c in range(3):
        p = max(range(c, 3), key=lambda r: abs(M[r][c]))
        M[c], M[p] = M[p], M[c]
        for r in range(3):
            if r != c:
                f = M[r][c] / M[c][c]
                for k in range(c, 4):
                    M[r][k] -= f * M[c][k]
    return [M[r][3] / M[r][r] for r in range(3)]


def triangulate(cams, obs):
    """obs: [(camera index, (u, v))], 2+ views. DLT on undistorted normalised coordinates, then
    Gauss-Newton on the pixel reprojection error (distortion included)."""
    A, b = [], []
    for c, (u, v) in obs:
        x, y = undistort_pixel(cams[c], u, v)
        R, T = cams[c]["R"], cams[c]["T"]
        for coord, row in ((x, 0), (y, 1)):
            A.append([coord * R[2][k] - R[row][k] for k in range(3)])
            b.append(T[row] - coord * T[2])
    AtA = [[sum(A[i][r] * A[i][c] for i in range(len(A))) for c in range(3)] for r in range(3)]
    Atb = [sum(A[i][r] * b[i] for i in range(len(A))) for r in range(3)]
    X = solve3(AtA, Atb)
    for _ in range(10):
        res, J = [], []
        for c, (u, v) in obs:
            p = project(cams[c], X)
            res += [p[0] - u, p[1] - v]
            cols = []
            for k in range(3):
                Xh = X[:]
                Xh[k] += 1e-4
                q = project(cams[c], Xh)
                cols.append(((q[0] - p[0]) / 1e-4, (q[1] - p[1]) / 1e-4))
            J.append([cols[k][0] for k in range(3)])
            J.append([cols[k][1] for k in range(3)])
        JtJ = [[sum(J[i][r] * J[i][c] for i in range(len(J))) for c in range(3)]
               for r in range(3)]
        Jtr = [sum(J[i][r] * res[i] for i in range(len(J))) for r in range(3)]
        dX = solve3(JtJ, [-g for g in Jtr])
        X = [X[k] + dX[k] for k in range(3)]
        if sum(d * d for d in dX) < 1e-12:
            break
    err = [math.hypot(*(a - b for a, b in zip(project(cams[c], X), uv))) for c, uv in obs]
    return X, err


def frame_number(path):
    m = re.search(r"(\d+)\D*$", os.path.splitext(os.path.basename(path))[0])
    return int(m.group(1)) if m else None


CAMERAS = ("left", "middle", "right")  # calibration order: camera 1 is the left one


def triangulated_frame(cams, lm_dir, subject, frame, cache):
    key = (subject, frame)
    if key in cache:
        return cache[key]
    views = []
    for c, name in enumerate(CAMERAS):
        for p in glob.glob(os.path.join(lm_dir, subject, name, "*.pts")):
            if frame_number(p) == frame:
                views.append((c, read_pts(p)))
    if len(views) < 2:
        raise SystemExit("%s frame %d: dlib landmarks in %d camera(s), need 2" %
                         (subject, frame, len(views)))
    points, errs = [], []
    for i in range(len(views[0][1])):
        X, e = triangulate(cams, [(c, pts[i]) for c, pts in views])
        points.append(X)
        errs.append(e)
    inner_e = [x for i in IBUG_INNER for x in errs[i]]
    out = {"points": points, "views": [CAMERAS[c] for c, _ in views],
           "reprojection_rms_inner_px": math.sqrt(mean([x * x for x in inner_e])),
           "camera1_pts": dict(views).get(0)}
    cache[key] = out
    return out


def cmd_collect_utwente(args):
    cams = read_rig(option(args, "--rig"))
    lm_dir = option(args, "--lm")
    out = option(args, "--out")
    cache, rows = {}, []
    for fold in args:
        for alg, init, d in fit_dirs(fold):
            for r in load_fits(d):
                stem = os.path.splitext(os.path.basename(r["image"]))[0]
                subject = stem.split("_")[0]
                row = base_row(r, "utwente", subject, alg, init, os.path.basename(fold))
                row["points"] = "inner51"
                if r["status"] != "no_face":
                    tri = triangulated_frame(cams, lm_dir, subject, frame_number(stem), cache)
                    row.update(shape_errors(r["shape_camera_mm"], tri["points"], IBUG_INNER))
                    row["rms2d_px"] = rms2d(r["landmarks"], tri["camera1_pts"])
                    row["rms2d_inner_px"] = rms2d(r["landmarks"], tri["camera1_pts"],
                                                  IBUG_INNER)
                rows.append(row)
    if not rows:
        raise SystemExit("collect-utwente: no fits found")
    write_rows(out, rows)
    with open(os.path.splitext(out)[0] + "_reference.md", "w") as f:
        f.write("| subject | frame | views | reprojection RMS px (inner 51) |\n|---|---|---|---|\n")
        for (s, fr), t in sorted(cache.items()):
            f.write("| %s | %d | %s | %.2f |\n" % (s, fr, "+".join(t["views"]),
                                                  t["reprojection_rms_inner_px"]))
    print("collect-utwente: %d fits, %d reference frames -> %s" % (len(rows), len(cache), out))


# ------------------------------------------------------------------------------------------
# report


def num(r, k):
    v = r.get(k, "")
    return float(v) if v not in ("", None) else None


def values(rows, k):
    return [x for x in (num(r, k) for r in rows) if x is not None]


def ms(v, digits=1):
    return "%s +- %s" % (fmt(mean(v), digits), fmt(std(v), digits)) if v else "-"


def med(v, digits=1):
    return fmt(statistics.median(v), digits) if v else "-"


def alg_key(a):
    return ALG_ORDER.index(a) if a in ALG_ORDER else 99


def table(rows, by_subject=False):
    groups = {}
    for r in rows:
        key = (r["algorithm"], r["init"]) + ((r["subject"],) if by_subject else ())
        groups.setdefault(key, []).append(r)
    out = ["| algorithm | init |%s fits | failed | eq. 50 mm | median | centred mm | median | "
           "centred+scaled mm | size ratio | depth offset mm | 2D RMS px | median | statuses |" %
           (" subject |" if by_subject else ""),
           "|---" * (14 + by_subject) + "|"]
    for key in sorted(groups, key=lambda k: (alg_key(k[0]),) + k[1:]):
        g = groups[key]
        ok = [r for r in g if r["status"] != "no_face"]
        st = {}
        for r in g:
            st[r["status"]] = st.get(r["status"], 0) + 1
        out.append("| %s | %s |%s %d | %d | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s |" % (
            key[0].upper(), key[1], (" %s |" % key[2]) if by_subject else "", len(g),
            len(g) - len(ok), ms(values(ok, "err3d_mm")), med(values(ok, "err3d_mm")),
            ms(values(ok, "err3d_centred_mm")), med(values(ok, "err3d_centred_mm")),
            ms(values(ok, "err3d_centred_scaled_mm")), ms(values(ok, "size_ratio"), 3),
            ms(values(ok, "depth_offset_mm")), ms(values(ok, "rms2d_px"), 2),
            med(values(ok, "rms2d_px"), 2),
            ", ".join("%s %d" % kv for kv in sorted(st.items()))))
    return "\n".join(out)


def plot_algorithms(rows, set_name, path, title):
    """Box plots per algorithm and start (box: quartiles, whiskers: 5-95 %, log scale: a lost
    fit is hundreds of mm off and would flatten everything else)."""
    import plotlib
    algs = sorted({r["algorithm"] for r in rows}, key=alg_key)
    inits = ["detector", "landmarks"]
    fig, axes = plotlib.plt.subplots(1, 2, figsize=(9.0, 3.9), dpi=100)
    for ax, metric, label in zip(axes, ("err3d_mm", "err3d_centred_mm"),
                                 ("eq. 50, absolute", "eq. 50, centroids removed")):
        data, pos, colours = [], [], []
        for i, a in enumerate(algs):
            for j, init in enumerate(inits):
                v = values([r for r in rows if r["algorithm"] == a and r["init"] == init and
                            r["status"] != "no_face"], metric)
                data.append(v if v else [float("nan")])
                pos.append(3 * i + j)
                colours.append((plotlib.style(a)[0], 1.0 if j == 0 else 0.45))
        bp = ax.boxplot(data, positions=pos, widths=0.8, whis=(5, 95), patch_artist=True,
                        flierprops={"markersize": 2})
        for box, (c, alpha) in zip(bp["boxes"], colours):
            box.set_facecolor(c)
            box.set_alpha(alpha)
        for m in bp["medians"]:
            m.set_color("black")
        ax.axhline(PAPER_TABLE1[0], color="black", linestyle="--", linewidth=1,
                   label="paper table 1 (BU-4DFE, ESFA): %.2f mm" % PAPER_TABLE1[0])
        ax.set_yscale("log")
        ax.set_xticks([3 * i + 0.5 for i in range(len(algs))])
        ax.set_xticklabels([a.upper() for a in algs], rotation=45, fontsize=8)
        ax.set_ylabel("3D RMS error, mm (log)")
        ax.set_title(label, fontsize=10)
        ax.grid(True, axis="y", alpha=0.3, which="both")
        ax.legend(fontsize=7)
    fig.suptitle(title + "\n(left box of each pair: detector start, pale right box: landmark "
                 "start; whiskers 5-95 %)", fontsize=9)
    fig.tight_layout()
    fig.savefig(path)
    plotlib.plt.close(fig)


def plot_subjects(rows, path, title):
    import plotlib
    import numpy as np
    rows = [r for r in rows if r["init"] == "detector" and r["status"] != "no_face"]
    algs = sorted({r["algorithm"] for r in rows}, key=alg_key)
    subjects = sorted({r["subject"] for r in rows})
    fig, axes = plotlib.plt.subplots(1, 2, figsize=(9.0, 3.8), dpi=100)
    width = 0.8 / max(1, len(algs))
    x = np.arange(len(subjects))
    for ax, metric, label in zip(axes, ("err3d_mm", "err3d_centred_mm"),
                                 ("eq. 50, absolute", "centroids removed")):
        for j, a in enumerate(algs):
            m = [mean(values([r for r in rows if r["subject"] == s and r["algorithm"] == a],
                             metric)) for s in subjects]
            e = [std(values([r for r in rows if r["subject"] == s and r["algorithm"] == a],
                            metric)) for s in subjects]
            colour, _, lab = plotlib.style(a)
            ax.bar(x - 0.4 + (j + 0.5) * width, m, width, yerr=e, capsize=1.5, color=colour,
                   label=lab, edgecolor="black", linewidth=0.3)
        ax.axhline(PAPER_TABLE1[0], color="black", linestyle="--", linewidth=1,
                   label="paper table 1")
        ax.set_xticks(x)
        ax.set_xticklabels(subjects)
        ax.set_ylabel("3D RMS error, mm")
        ax.set_title(label, fontsize=10)
        ax.grid(True, axis="y", alpha=0.3)
    axes[1].legend(fontsize=6, ncol=2)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path)
    plotlib.plt.close(fig)


def cmd_report(args):
    out = option(args, "--out")
    quick = option(args, "--quick", "0") == "1"
    models = option(args, "--models")
    machine = option(args, "--machine")
    timings = option(args, "--timings")
    bounds = {k: float(option(args, "--max-" + k)) for k in
              ("synthetic-centred", "synthetic-abs", "utwente-centred", "utwente-rms2d")
              if "--max-" + k in args}
    rows = []
    for p in args:
        with open(p, newline="") as f:
            rows += list(csv.DictReader(f))
    # one CSV, the columns the brief asks for first
    write_rows(os.path.join(out, "shape3d.csv"), rows)
    syn = [r for r in rows if r["set"] == "synthetic"]
    ut = [r for r in rows if r["set"] == "utwente"]
    if syn:
        plot_algorithms(syn, "synthetic", os.path.join(out, "exp4-synthetic.png"),
                        "Synthetic faces not in the model, exact 3D truth")
    if ut:
        plot_algorithms(ut, "utwente", os.path.join(out, "exp4-utwente.png"),
                        "UTwente held-out frames vs stereo (inner 51)")
        plot_subjects(ut, os.path.join(out, "exp4-utwente-subjects.png"),
                      "UTwente per subject, detector start (mean, bars: std over held-out frames)")

    L = ["# Experiment 4: 3D shape recovery from one view%s" % (" (quick)" if quick else ""), ""]
    if machine:
        L += ["Machine: " + open(machine).read().strip(), ""]
    if models:
        L += ["```", open(models).read().strip(), "```", ""]
    L += ["Paper, table 1 (BU-4DFE, ESFA, 14 subjects, ~8400 frames, eq. 50 against the dense "
          "scans looked up at the fitted points): **%.2f +- %.2f mm** overall. Different data "
          "from both sets below." % PAPER_TABLE1, ""]
    if syn:
        L += ["## Synthetic faces not in the model (exact 3D truth from the generator, all 68 "
              "points)", "", "mean +- std over the fitted faces; 2D RMS against the exact "
              "projections.", "", table(syn), "", "![synthetic](exp4-synthetic.png)", ""]
    if ut:
        L += ["## UTwente held-out frames, camera 1 vs the stereo triangulation of dlib's "
              "points (inner 51 points)", "", "mean +- std over the held-out frames; 2D RMS "
              "over all 68 points against dlib in the fitted image.", "", table(ut), "",
              "![UTwente](exp4-utwente.png)", "", "Per subject:", "",
              table(ut, by_subject=True), "", "![UTwente per subject](exp4-utwente-subjects.png)",
              ""]
        ref = os.path.join(os.path.dirname(args[-1]) if args else out, "rows_reference.md")
        for p in args:
            cand = os.path.splitext(p)[0] + "_reference.md"
            if os.path.exists(cand):
                ref = cand
        if os.path.exists(ref):
            L += ["Triangulated reference frames:", "", open(ref).read().strip(), ""]
    if timings:
        L += ["## Timings (s)", "", "| part | seconds |", "|---|---|"]
        for line in open(timings).read().splitlines()[1:]:
            L.append("| %s |" % " | ".join(line.split("\t")))
        L.append("")

    failures = []
    if bounds:
        L += ["## Quick-mode bounds (mean over the ESFA and ERSFA fits; a fit without a face "
              "fails the check)", "",
              "| check | measured | bound | |", "|---|---|---|---|"]
        # Synthetic: from the landmarks (the detector's misses on the renders are not what
        # this experiment measures); UTwente: from the detector, the product's default.
        checks = [("synthetic-centred", syn, "landmarks", "err3d_centred_mm",
                   "synthetic, landmark start: eq. 50 centred mm"),
                  ("synthetic-abs", syn, "landmarks", "err3d_mm",
                   "synthetic, landmark start: eq. 50 absolute mm"),
                  ("utwente-centred", ut, "detector", "err3d_centred_mm",
                   "UTwente, detector start: eq. 50 centred mm"),
                  ("utwente-rms2d", ut, "detector", "rms2d_px",
                   "UTwente, detector start: 2D RMS vs dlib px")]
        for key, sel, init, metric, label in checks:
            if key not in bounds:
                continue
            sel = [r for r in sel if r["init"] == init and r["algorithm"] in ("esfa", "ersfa")]
            failed = [r for r in sel if r["status"] == "no_face"]
            v = values([r for r in sel if r["status"] != "no_face"], metric)
            m = mean(v)
            ok = bool(v) and not failed and m <= bounds[key]
            L.append("| %s | %s | <= %g | %s |" % (label, fmt(m), bounds[key],
                                                   "ok" if ok else "**VIOLATED**"))
            if not ok:
                failures.append("%s: mean %s over %d fits (%d without a face), bound %g" %
                                (label, fmt(m), len(sel), len(failed), bounds[key]))
        L.append("")
    tmp = os.path.join(out, "summary.md.tmp")
    open(tmp, "w").write("\n".join(L))
    os.replace(tmp, os.path.join(out, "summary.md"))
    print("\n".join(L))
    if failures:
        for f in failures:
            print("exp4_shape3d: BOUND VIOLATED: " + f, file=sys.stderr)
        return 1
    return 0


def main():
    return run_subcommand(__doc__, {"collect-synthetic": cmd_collect_synthetic,
                                    "collect-utwente": cmd_collect_utwente, "report": cmd_report})


if __name__ == "__main__":
    sys.exit(main())
