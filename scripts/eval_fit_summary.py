#!/usr/bin/env python3
"""Summaries for scripts/eval_fit_real.sh (standard library only).

  imm --gt DIR [--title T] [--json FILE] ALG=FITDIR[,FITDIR...] ...
      aam25d-fit outputs on IMM images against the ground-truth landmarks beside the images
      (NN-K?.dat: 58 points, 0-based pixels as aam25d reads them): per algorithm images,
      detector failures, share within 7.5 px point RMS, median RMS, mean iterations, ms per fit.
  utwente --rig RIG.yml --lm DIR [--json FILE] FOLD_DIR...
      held-out UTwente frames: the fitted 3D shape (shape_camera_mm, camera-1 frame) against the
      stereo triangulation of the same frame's dlib landmarks in all cameras (eq. 50 of the
      paper), and the 2D RMS against dlib's landmarks in the fitted camera-1 image.
  video --track VIDEO.json --ref DIR [--train-step N] [--json FILE]
      a tracked video: frames, share tracked without re-detection, times, and agreement with
      dlib's 68 points on the frames whose .pts are in DIR (STEM_NNNNNN.pts).
  letterbox-pts SRC DST SRC_W SRC_H W H
      iBUG .pts of SRC/*.pts mapped into an image letterboxed from SRC_WxSRC_H into WxH
      (scaled to fit, centred), written to DST.
"""
import glob
import json
import math
import os
import re
import statistics
import sys

THRESHOLD_PX = 7.5
IBUG_INNER = list(range(17, 68))  # iBUG points 18-68: everything but the jaw line (1-17)


# ------------------------------------------------------------------------------------------
# landmark files


def read_pts(path):
    """iBUG .pts -> 0-based pixel coordinates (aam25d's convention)."""
    text = open(path).read()
    body = text[text.index("{") + 1:text.index("}")].split()
    v = [float(t) for t in body]
    return [(v[i] - 1.0, v[i + 1] - 1.0) for i in range(0, len(v), 2)]


def read_dat(path):
    """IMM 'index x y' lines, read as aam25d reads them (no offset)."""
    pts = []
    for line in open(path):
        t = line.split()
        if len(t) == 3:
            pts.append((float(t[1]), float(t[2])))
    return pts


def write_pts(path, pts):
    with open(path, "w") as f:
        f.write("version: 1\nn_points: %d\n{\n" % len(pts))
        for x, y in pts:
            f.write("%.3f %.3f\n" % (x + 1.0, y + 1.0))
        f.write("}\n")


def rms2d(a, b, idx=None):
    idx = range(len(b)) if idx is None else idx
    return math.sqrt(sum((a[i][0] - b[i][0]) ** 2 + (a[i][1] - b[i][1]) ** 2 for i in idx) /
                     len(idx))


def median(v):
    return statistics.median(v) if v else float("nan")


def mean(v):
    return sum(v) / len(v) if v else float("nan")


def std(v):
    return statistics.pstdev(v) if len(v) > 1 else 0.0


def fmt(x, digits=2):
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "-"
    return "%.*f" % (digits, x)


def load_fits(dirs):
    out = []
    for d in dirs:
        for path in sorted(glob.glob(os.path.join(d, "*.json"))):
            rec = json.load(open(path))
            if "frames" in rec:  # a video, not an image
                continue
            out.append(rec)
    return out


def parse_alg_dirs(args):
    order, dirs = [], {}
    for a in args:
        alg, _, ds = a.partition("=")
        if alg not in dirs:
            order.append(alg)
            dirs[alg] = []
        dirs[alg] += [d for d in ds.split(",") if d]
    return order, dirs


def option(args, name, default=None):
    if name in args:
        i = args.index(name)
        value = args[i + 1]
        del args[i:i + 2]
        return value
    return default


# ------------------------------------------------------------------------------------------
# IMM


def cmd_imm(args):
    gt_dir = option(args, "--gt")
    title = option(args, "--title", "IMM")
    json_out = option(args, "--json")
    order, dirs = parse_alg_dirs(args)
    rows, result = [], {}
    order_check = []
    for alg in order:
        fits = load_fits(dirs[alg])
        errors, iters, times, statuses = [], [], [], {}
        no_face = 0
        for r in fits:
            stem = os.path.splitext(os.path.basename(r["image"]))[0]
            gt = read_dat(os.path.join(gt_dir, stem + ".dat"))
            statuses[r["status"]] = statuses.get(r["status"], 0) + 1
            times.append(r["time_ms"])
            if r["status"] == "no_face":
                no_face += 1
                errors.append(float("inf"))
                continue
            lm = r["landmarks"]
            if len(lm) != len(gt):
                raise SystemExit("%s: %d landmarks in the fit, %d in the ground truth" %
                                 (r["image"], len(lm), len(gt)))
            e = rms2d(lm, gt)
            errors.append(e)
            iters.append(r["iterations"])
            if e <= THRESHOLD_PX:
                # Order check: for a good fit each point's nearest ground-truth landmark is
                # itself when the JSON order is the .dat order.
                same = 0
                for i, p in enumerate(lm):
                    j = min(range(len(gt)), key=lambda k: (p[0] - gt[k][0]) ** 2 +
                            (p[1] - gt[k][1]) ** 2)
                    same += i == j
                order_check.append(same / len(lm))
        n = len(fits)
        within = sum(e <= THRESHOLD_PX for e in errors)
        res = {
            "images": n,
            "detector_failures": no_face,
            "within_7_5_px": within,
            "share_within_7_5_px": within / n if n else float("nan"),
            "median_rms_px": median(errors),
            "mean_iterations": mean(iters),
            "mean_ms_per_fit": mean(times),
            "statuses": statuses,
        }
        result[alg] = res
        rows.append("| %s | %d | %d | %.1f %% (%d) | %s | %s | %s | %s |" %
                    (alg.upper(), n, no_face, 100 * res["share_within_7_5_px"], within,
                     fmt(res["median_rms_px"]), fmt(res["mean_iterations"], 1),
                     fmt(res["mean_ms_per_fit"], 0), ", ".join(
                         "%s %d" % (k, v) for k, v in sorted(statuses.items()))))
    print("%s\n" % title)
    print("| algorithm | images | detector failures | within 7.5 px | median RMS px | "
          "mean iterations | ms per fit | statuses |")
    print("|---|---|---|---|---|---|---|---|")
    print("\n".join(rows))
    if order_check:
        print("\nlandmark order check: in fits within 7.5 px, %.1f %% of the points have their "
              "own ground-truth landmark as the nearest one (%d fits)" %
              (100 * mean(order_check), len(order_check)))
    if json_out:
        json.dump(result, open(json_out, "w"), indent=2)


# ------------------------------------------------------------------------------------------
# UTwente: rig, undistortion, triangulation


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
    """Pixel -> undistorted normalised coordinates (OpenCV's model, fixed-point + Newton)."""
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
    """obs: [(camera index, (u, v))], 2+ views. Linear (DLT, inhomogeneous) on undistorted
    normalised coordinates, then Gauss-Newton on the pixel reprojection error (distortion
    included)."""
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
        raise SystemExit("%s frame %d: landmarks in %d camera(s), need 2" %
                         (subject, frame, len(views)))
    n = len(views[0][1])
    points, errs = [], []
    for i in range(n):
        X, e = triangulate(cams, [(c, pts[i]) for c, pts in views])
        points.append(X)
        errs.append(e)
    inner_e = [x for i in IBUG_INNER for x in errs[i]]
    all_e = [x for e in errs for x in e]
    out = {
        "points": points,
        "views": [CAMERAS[c] for c, _ in views],
        "reprojection_rms_px": math.sqrt(mean([x * x for x in all_e])),
        "reprojection_rms_inner_px": math.sqrt(mean([x * x for x in inner_e])),
        "camera1_pts": dict(views).get(0),
    }
    cache[key] = out
    return out


def rms3d(a, b, idx):
    return math.sqrt(sum(sum((a[i][k] - b[i][k]) ** 2 for k in range(3)) for i in idx) /
                     len(idx))


def size(a, idx):
    """Centroid size (RMS distance from the origin) of already centred points."""
    return math.sqrt(sum(sum(a[i][k] ** 2 for k in range(3)) for i in idx) / len(idx))


def centred(a, idx):
    c = [mean([a[i][k] for i in idx]) for k in range(3)]
    return [[p[k] - c[k] for k in range(3)] for p in a], c


def cmd_utwente(args):
    rig = option(args, "--rig")
    lm_dir = option(args, "--lm")
    json_out = option(args, "--json")
    cams = read_rig(rig)
    cache = {}
    records = []  # one per (fold, algorithm, init, image)
    for fold in args:
        for fit_dir in sorted(glob.glob(os.path.join(fold, "fit_*_*"))):
            _, alg, init = os.path.basename(fit_dir).split("_", 2)
            for r in load_fits([fit_dir]):
                stem = os.path.splitext(os.path.basename(r["image"]))[0]
                subject = stem.split("_")[0]
                frame = frame_number(stem)
                rec = {"fold": os.path.basename(fold), "algorithm": alg, "init": init,
                       "subject": subject, "frame": frame, "status": r["status"],
                       "iterations": r.get("iterations"), "time_ms": r["time_ms"]}
                if r["status"] != "no_face":
                    tri = triangulated_frame(cams, lm_dir, subject, frame, cache)
                    S = r["shape_camera_mm"]
                    T = tri["points"]
                    allp = list(range(len(T)))
                    Sc, cs = centred(S, IBUG_INNER)
                    Tc, ct = centred(T, IBUG_INNER)
                    ratio = size(Sc, IBUG_INNER) / size(Tc, IBUG_INNER)
                    Ss = [[x / ratio for x in p] for p in Sc]
                    rec.update({
                        "views": tri["views"],
                        "rms3d_mm": rms3d(S, T, allp),
                        "rms3d_inner_mm": rms3d(S, T, IBUG_INNER),
                        "rms3d_inner_centred_mm": rms3d(Sc, Tc, IBUG_INNER),
                        "rms3d_inner_centred_scaled_mm": rms3d(Ss, Tc, IBUG_INNER),
                        "size_ratio": ratio,
                        "offset_mm": [cs[k] - ct[k] for k in range(3)],
                        "rms2d_px": rms2d(r["landmarks"], tri["camera1_pts"]),
                        "rms2d_inner_px": rms2d(r["landmarks"], tri["camera1_pts"], IBUG_INNER),
                        "triangulation_reprojection_rms_px": tri["reprojection_rms_px"],
                        "triangulation_reprojection_rms_inner_px":
                            tri["reprojection_rms_inner_px"],
                    })
                records.append(rec)
    if not records:
        raise SystemExit("utwente: no fits found")

    print("Triangulated reference frames (dlib landmarks, DLT on undistorted coordinates + "
          "Gauss-Newton on the pixel reprojection error):\n")
    print("| subject | frame | views | reprojection RMS px (all 68) | inner 51 |")
    print("|---|---|---|---|---|")
    for (s, f), t in sorted(cache.items()):
        print("| %s | %d | %s | %.2f | %.2f |" % (s, f, "+".join(t["views"]),
                                                 t["reprojection_rms_px"],
                                                 t["reprojection_rms_inner_px"]))
    print()
    print("Fitted camera-1 (left) image vs the stereo triangulation of the same frame; mean +- "
          "std over the held-out frames. 3D eq. 50: RMS over the points of the 3D distance in "
          "the camera-1 frame, no alignment. 'centred': both inner-face centroids moved to the "
          "origin (no position error); 'centred+scaled': the fitted shape also scaled to the "
          "triangulated one's size. size ratio: fitted / triangulated inner-face centroid size. "
          "depth offset: fitted minus triangulated inner-face centroid z. 2D: fitted landmarks "
          "against dlib's in the fitted image.\n")
    groups = {}
    for r in records:
        groups.setdefault((r["algorithm"], r["init"]), []).append(r)
    alg_order = ["esfa", "sfa", "enfa", "nfa", "ersfa", "rsfa", "ernfa", "rnfa"]
    keys = sorted(groups, key=lambda k: (alg_order.index(k[0]) if k[0] in alg_order else 99,
                                         k[1]))
    metrics = ("rms3d_mm", "rms3d_inner_mm", "rms3d_inner_centred_mm",
               "rms3d_inner_centred_scaled_mm", "size_ratio", "rms2d_px", "rms2d_inner_px")
    summary = {}

    def row(alg, init, s, sel):
        ok = [r for r in sel if "rms3d_mm" in r]
        dz = [r["offset_mm"][2] for r in ok]

        def ms(v, digits=2):
            return "%s +- %s" % (fmt(mean(v), digits), fmt(std(v), digits)) if v else "-"

        summary["%s/%s/%s" % (alg, init, s)] = {
            "frames": len(sel), "failures": len(sel) - len(ok),
            **{k: {"mean": mean([r[k] for r in ok]), "std": std([r[k] for r in ok])}
               for k in metrics},
            "depth_offset_mm": {"mean": mean(dz), "std": std(dz)},
        }
        cells = [ms([r[k] for r in ok], 3 if k == "size_ratio" else 1 if "3d" in k else 2)
                 for k in metrics]
        cells.insert(5, ms(dz, 1))
        return "| %s | %s | %s | %d | %d | %s |" % (alg.upper(), init, s, len(sel),
                                                    len(sel) - len(ok), " | ".join(cells))

    header = ("| algorithm | init | subject | frames | fit failures | 3D RMS all 68 mm | "
              "3D RMS inner 51 mm | inner, centred mm | inner, centred+scaled mm | size ratio | "
              "depth offset mm | 2D RMS all px | 2D RMS inner px |\n" + "|---" * 13 + "|")
    print("All subjects:\n")
    print(header)
    for alg, init in keys:
        print(row(alg, init, "all", groups[(alg, init)]))
    print("\nPer subject:\n")
    print(header)
    for alg, init in keys:
        rs = groups[(alg, init)]
        for s in sorted({r["subject"] for r in rs}):
            print(row(alg, init, s, [r for r in rs if r["subject"] == s]))
    if json_out:
        json.dump({"summary": summary, "records": records}, open(json_out, "w"), indent=2)


# ------------------------------------------------------------------------------------------
# video


def cmd_video(args):
    track = option(args, "--track")
    ref_dir = option(args, "--ref")
    train_step = int(option(args, "--train-step", "0"))
    json_out = option(args, "--json")
    v = json.load(open(track))
    frames = v["frames"]
    n = len(frames)
    tracked = sum(f["init"] == "tracked" for f in frames)
    redetected = sum(bool(f.get("redetected")) for f in frames)
    statuses = {}
    for f in frames:
        statuses[f["status"]] = statuses.get(f["status"], 0) + 1
    times = [f["time_ms"] for f in frames]
    iters = [f["iterations"] for f in frames if f["status"] != "no_face"]
    stem = os.path.splitext(os.path.basename(v["video"]))[0]
    agree = {"training": [], "other": []}
    agree_inner = {"training": [], "other": []}
    by_index = {f["frame"]: f for f in frames}
    ref_frames = missing_dlib = 0
    for image in sorted(glob.glob(os.path.join(ref_dir, "*.png"))):
        k = frame_number(image)
        if k not in by_index:
            continue
        ref_frames += 1
        p = os.path.splitext(image)[0] + ".pts"
        if not os.path.exists(p):
            missing_dlib += 1
            continue
        f = by_index[k]
        if f["status"] == "no_face":
            continue
        d = read_pts(p)
        kind = "training" if train_step and k % train_step == 0 else "other"
        agree[kind].append(rms2d(f["landmarks"], d))
        agree_inner[kind].append(rms2d(f["landmarks"], d, IBUG_INNER))
    res = {
        "video": v["video"], "algorithm": v["algorithm"], "frames": n,
        "tracked_without_redetection": tracked, "share_tracked": tracked / n,
        "redetections": redetected, "statuses": statuses,
        "mean_ms": mean(times), "median_ms": median(times),
        "p95_ms": sorted(times)[int(0.95 * (n - 1))], "mean_iterations": mean(iters),
        "fps_tracking": 1000 / mean(times),
        "dlib_reference_frames": ref_frames, "dlib_no_face": missing_dlib,
        "agreement": {k: {"frames": len(agree[k]), "mean_px": mean(agree[k]),
                          "median_px": median(agree[k]), "std_px": std(agree[k]),
                          "max_px": max(agree[k]) if agree[k] else float("nan"),
                          "inner_mean_px": mean(agree_inner[k]),
                          "inner_median_px": median(agree_inner[k])} for k in agree},
    }
    print("| video | algorithm | frames | tracked without re-detection | re-detections | "
          "statuses | mean iterations | mean ms/frame | median ms/frame | 95th pct ms |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    print("| %s | %s | %d | %.1f %% (%d) | %d | %s | %.1f | %.1f | %.1f | %.1f |" %
          (os.path.basename(v["video"]), v["algorithm"].upper(), n, 100 * res["share_tracked"],
           tracked, redetected, ", ".join("%s %d" % kv for kv in sorted(statuses.items())),
           res["mean_iterations"], res["mean_ms"], res["median_ms"], res["p95_ms"]))
    print()
    print("Agreement with dlib's 68 points (an independent detector, NOT ground truth), point "
          "RMS in px; %d reference frames%s:\n" %
          (ref_frames, ", dlib found no face in %d" % missing_dlib if missing_dlib else ""))
    print("| frames | n | mean px (all 68) | median | std | max | inner 51 mean | inner median |")
    print("|---|---|---|---|---|---|---|---|")
    labels = {"training": "in the model's training set (dlib landmarks, every %d)" % train_step,
              "other": "not in the training set"}
    for k in ("training", "other"):
        a = res["agreement"][k]
        if a["frames"]:
            print("| %s | %d | %s | %s | %s | %s | %s | %s |" %
                  (labels[k], a["frames"], fmt(a["mean_px"]), fmt(a["median_px"]),
                   fmt(a["std_px"]), fmt(a["max_px"]), fmt(a["inner_mean_px"]),
                   fmt(a["inner_median_px"])))
    if json_out:
        json.dump(res, open(json_out, "w"), indent=2)


# ------------------------------------------------------------------------------------------


def cmd_letterbox_pts(args):
    src, dst = args[0], args[1]
    sw, sh, w, h = (int(a) for a in args[2:6])
    s = min(w / sw, h / sh)
    nw, nh = math.floor(sw * s + 0.5), math.floor(sh * s + 0.5)  # as std::lround
    ox, oy = (w - nw) // 2, (h - nh) // 2
    n = 0
    for p in sorted(glob.glob(os.path.join(src, "*.pts"))):
        pts = [(s * (x + 0.5) - 0.5 + ox, s * (y + 0.5) - 0.5 + oy) for x, y in read_pts(p)]
        write_pts(os.path.join(dst, os.path.basename(p)), pts)
        n += 1
    print("letterbox-pts: %d files, scale %.4f, offset (%d, %d)" % (n, s, ox, oy))


def main():
    if len(sys.argv) < 2 or sys.argv[1] in ("-h", "--help"):
        print(__doc__)
        return 0
    cmd, args = sys.argv[1], sys.argv[2:]
    {"imm": cmd_imm, "utwente": cmd_utwente, "video": cmd_video,
     "letterbox-pts": cmd_letterbox_pts}[cmd](args)
    return 0


if __name__ == "__main__":
    sys.exit(main())
