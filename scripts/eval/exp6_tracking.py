#!/usr/bin/env python3
"""Experiment 6 (tracking the talking-face video, the paper's section 6.5 / figure 13).

  letterbox-pts SRC DST SRC_W SRC_H W H
      iBUG .pts of SRC/*.pts mapped into an image letterboxed from SRC_WxSRC_H into WxH
      (scaled to fit, centred; as aam25d-eval-video-tool letterbox), written to DST.
  report --out DIR --ref DIR [--train-step N] [--quick 0|1] [--model F] [--machine F]
         [--timings F] [--logs DIR] [--min-tracked SHARE] [--max-mean-rms PX] [--max-median-ms MS]
         ALG=VIDEO.json...
      frames.csv (frame, algorithm, rms_vs_dlib_px or empty, status, ms, ...), summary.md and
      exp6-*.png from aam25d-fit's video JSONs; agreement with dlib's 68 points on the frames
      whose STEM_NNNNNN.pts are in --ref. Frames that are multiples of --train-step were model
      training images (dlib's points): they are reported apart and left out of the legend
      values. --logs DIR: DIR/track_ALG.log holds 'cpu_seconds USER SYS' (/usr/bin/time) for
      the CPU time per frame. With the --min/--max bounds (quick mode), exits 1 when one is violated (each
      algorithm is checked).

A frame counts as tracked when it started from the previous frame (init "tracked", no
re-detection) and its status is neither diverged nor no_face.
"""
import csv
import glob
import json
import math
import os
import re
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from evalutil import option, mean, median, std, read_pts, rms2d, run_subcommand  # noqa: E402

IBUG_INNER = list(range(17, 68))
ALG_ORDER = ["po2d", "sic2d", "po2d3d", "sic2d3d", "nfa", "enfa", "sfa", "esfa", "rnfa", "ernfa", "rsfa", "ersfa"]


def fmt(x, digits=2):
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "-"
    return "%.*f" % (digits, x)


def write_pts(path, pts):
    with open(path, "w") as f:
        f.write("version: 1\nn_points: %d\n{\n" % len(pts))
        for x, y in pts:
            f.write("%.3f %.3f\n" % (x + 1.0, y + 1.0))
        f.write("}\n")


def frame_number(path):
    m = re.search(r"(\d+)\D*$", os.path.splitext(os.path.basename(path))[0])
    return int(m.group(1)) if m else None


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


def tracked(f):
    return (f["init"] == "tracked" and not f.get("redetected") and
            f["status"] not in ("diverged", "no_face"))


def cpu_seconds(log):
    """user + system seconds of the tracking process ('cpu_seconds U S' from /usr/bin/time)."""
    if not log or not os.path.exists(log):
        return None
    found = None
    for line in open(log, errors="replace"):
        if line.startswith("cpu_seconds "):
            t = line.split()
            found = float(t[1]) + float(t[2])
    return found


def analyse(alg, path, ref, train_step, log=None):
    v = json.load(open(path))
    frames = v["frames"]
    rows, agree, agree_inner, agree_train = [], [], [], []
    for f in frames:
        k = f["frame"]
        e = ei = None
        if k in ref and f["status"] != "no_face" and ref[k] is not None:
            e = rms2d(f["landmarks"], ref[k])
            ei = rms2d(f["landmarks"], ref[k], IBUG_INNER)
            if train_step and k % train_step == 0:
                agree_train.append(e)
            else:
                agree.append(e)
                agree_inner.append(ei)
        rows.append({"frame": k, "algorithm": alg,
                     "rms_vs_dlib_px": "" if e is None else "%.4f" % e,
                     "rms_inner_vs_dlib_px": "" if ei is None else "%.4f" % ei,
                     "training_frame": int(bool(train_step and k % train_step == 0)),
                     "status": f["status"], "init": f["init"],
                     "redetected": int(bool(f.get("redetected"))),
                     "iterations": f.get("iterations", ""), "ms": "%.2f" % f["time_ms"]})
    times = [f["time_ms"] for f in frames]
    n = len(frames)
    st = {}
    for f in frames:
        st[f["status"]] = st.get(f["status"], 0) + 1
    ntr = sum(tracked(f) for f in frames)
    res = {
        "algorithm": alg, "frames": n, "tracked": ntr, "share_tracked": ntr / n if n else 0,
        "redetections": sum(bool(f.get("redetected")) for f in frames),
        "shape_refits": sum(bool(f.get("shape_refit")) for f in frames),
        "statuses": st, "median_ms": median(times), "mean_ms": mean(times),
        "p95_ms": sorted(times)[int(0.95 * (n - 1))] if n else float("nan"),
        "mean_iterations": mean([f["iterations"] for f in frames if f["status"] != "no_face"]),
        "n_ref": len(agree), "mean_rms": mean(agree), "std_rms": std(agree),
        "median_rms": median(agree), "max_rms": max(agree) if agree else float("nan"),
        "mean_inner": mean(agree_inner), "n_train": len(agree_train),
        "mean_rms_train": mean(agree_train), "std_rms_train": std(agree_train),
        "times": times, "video": v["video"],
    }
    cpu = cpu_seconds(log)
    res["cpu_ms_per_frame"] = 1000 * cpu / n if cpu is not None and n else float("nan")
    return rows, res


def plots(out, rows, results, step):
    import plotlib
    import numpy as np
    # figure 13 style: RMS vs frame index, independent reference frames only
    fig, ax = plotlib.figure("Talking face: point RMS against dlib (every %dth frame, "
                             "training frames left out)" % step, "frame",
                             "RMS vs dlib (68 points), px", size=(8.0, 4.0))
    for res in results:
        a = res["algorithm"]
        sel = [r for r in rows if r["algorithm"] == a and r["rms_vs_dlib_px"] != "" and
               not r["training_frame"]]
        x = [int(r["frame"]) for r in sel]
        y = [float(r["rms_vs_dlib_px"]) for r in sel]
        plotlib.line(ax, a, x, y, label="%s (%.2f, %.2f)" % (plotlib.style(a)[2],
                                                             res["mean_rms"], res["std_rms"]))
    ax.set_ylim(bottom=0)
    plotlib.save(fig, os.path.join(out, "exp6-rms-vs-frame.png"))
    # time per frame: CDF
    fig, ax = plotlib.figure("Talking face: time per frame (1 thread)", "ms per frame",
                             "share of frames", size=(6.4, 4.0))
    for res in results:
        t = np.sort(np.array(res["times"]))
        colour, _, label = plotlib.style(res["algorithm"])
        ax.plot(t, np.arange(1, len(t) + 1) / len(t), color=colour,
                label="%s (median %.1f ms)" % (label, res["median_ms"]))
    ax.set_xscale("log")
    plotlib.save(fig, os.path.join(out, "exp6-time-cdf.png"))


def cmd_report(args):
    out = option(args, "--out")
    ref_dir = option(args, "--ref")
    train_step = int(option(args, "--train-step", "0"))
    quick = option(args, "--quick", "0") == "1"
    model = option(args, "--model")
    machine = option(args, "--machine")
    timings = option(args, "--timings")
    logs = option(args, "--logs")
    bounds = {k: float(option(args, "--" + k)) for k in
              ("min-tracked", "max-mean-rms", "max-median-ms") if "--" + k in args}
    ref, ref_missing = {}, []
    for image in sorted(glob.glob(os.path.join(ref_dir, "*.png"))):
        k = frame_number(image)
        p = os.path.splitext(image)[0] + ".pts"
        ref[k] = read_pts(p) if os.path.exists(p) else None
        if ref[k] is None:
            ref_missing.append(k)
    rows, results = [], []
    for a in args:
        alg, _, path = a.partition("=")
        log = os.path.join(logs, "track_%s.log" % alg) if logs else None
        r, res = analyse(alg, path, ref, train_step, log)
        rows += r
        results.append(res)
    results.sort(key=lambda r: ALG_ORDER.index(r["algorithm"])
                 if r["algorithm"] in ALG_ORDER else 99)
    fields = ["frame", "algorithm", "rms_vs_dlib_px", "rms_inner_vs_dlib_px", "training_frame",
              "status", "init", "redetected", "iterations", "ms"]
    tmp = os.path.join(out, "frames.csv.tmp")
    with open(tmp, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=fields)
        w.writeheader()
        w.writerows(rows)
    os.replace(tmp, os.path.join(out, "frames.csv"))
    plots(out, rows, results, frame_step(ref))

    train_frames = sorted(k for k in ref if train_step and k % train_step == 0)
    L = ["# Experiment 6: tracking the talking-face video%s" % (" (quick)" if quick else ""), ""]
    if machine:
        L += ["Machine: " + open(machine).read().strip(), ""]
    if model:
        L += ["```", open(model).read().strip(), "```", ""]
    L += ["## Tracking", "",
          "tracked: started from the previous frame (no re-detection) and not diverged or "
          "no_face. ms/frame: wall-clock time aam25d-fit records per frame (1 thread), which "
          "grows with the machine's load; CPU ms/frame: the tracking process's user + system "
          "time over the frames (from /usr/bin/time), which does not. Shape refits: tracked "
          "frames fitted again with the prior for an implausible shape (aam25d-fit "
          "--tracking-shape-sigmas).",
          "", "| algorithm | frames | tracked | re-detections | shape refits | statuses | "
          "mean iterations | ms/frame median | mean | 95th pct | CPU ms/frame |",
          "|---" * 11 + "|"]
    for r in results:
        L.append("| %s | %d | %.2f %% (%d) | %d | %d | %s | %.1f | %.1f | %.1f | %.1f | %s |" % (
            r["algorithm"].upper(), r["frames"], 100 * r["share_tracked"], r["tracked"],
            r["redetections"], r["shape_refits"], ", ".join("%s %d" % kv for kv in sorted(r["statuses"].items())),
            r["mean_iterations"], r["median_ms"], r["mean_ms"], r["p95_ms"],
            fmt(r["cpu_ms_per_frame"], 1)))
    L += ["", "## Agreement with dlib's 68 points (figure 13's legend values)", "",
          "dlib is an independent detector, **not ground truth** (the FGNET annotation is not in "
          "our data). Reference frames: every %d-th frame, %d in all%s. The %d multiples of %d "
          "(%s) were model training images with dlib's points and are **excluded** from the "
          "mean/std below (shown apart in the last columns)." % (
              frame_step(ref), len(ref),
              ", dlib found no face in %d (%s)" % (len(ref_missing), ref_missing)
              if ref_missing else "", len(train_frames), train_step,
              ", ".join(map(str, train_frames[:4])) + (", ..." if len(train_frames) > 4 else "")),
          "", "| algorithm | frames | mean px | std | median | max | inner 51 mean | "
          "training frames | training mean +- std |", "|---" * 9 + "|"]
    for r in results:
        L.append("| %s | %d | **%s** | %s | %s | %s | %s | %d | %s +- %s |" % (
            r["algorithm"].upper(), r["n_ref"], fmt(r["mean_rms"]), fmt(r["std_rms"]),
            fmt(r["median_rms"]), fmt(r["max_rms"]), fmt(r["mean_inner"]), r["n_train"],
            fmt(r["mean_rms_train"]), fmt(r["std_rms_train"])))
    L += ["", "![RMS vs frame](exp6-rms-vs-frame.png)", "", "![time CDF](exp6-time-cdf.png)", ""]
    if timings:
        L += ["## Timings (s)", "", "| part | seconds |", "|---|---|"]
        for line in open(timings).read().splitlines()[1:]:
            L.append("| %s |" % " | ".join(line.split("\t")))
        L.append("")
    failures = []
    if bounds:
        L += ["## Quick-mode bounds", "", "| algorithm | check | measured | bound | |",
              "|---|---|---|---|---|"]
        for r in results:
            for key, val, op in (("min-tracked", r["share_tracked"], ">="),
                                 ("max-mean-rms", r["mean_rms"], "<="),
                                 ("max-median-ms", r["median_ms"], "<=")):
                if key not in bounds:
                    continue
                b = bounds[key]
                ok = not math.isnan(val) and (val >= b if op == ">=" else val <= b)
                L.append("| %s | %s | %s | %s %g | %s |" % (r["algorithm"].upper(), key,
                                                            fmt(val, 3), op, b,
                                                            "ok" if ok else "**VIOLATED**"))
                if not ok:
                    failures.append("%s %s: measured %s, bound %s %g" %
                                    (r["algorithm"], key, fmt(val, 3), op, b))
        L.append("")
    tmp = os.path.join(out, "summary.md.tmp")
    open(tmp, "w").write("\n".join(L))
    os.replace(tmp, os.path.join(out, "summary.md"))
    summary = [{k: v for k, v in r.items() if k != "times"} for r in results]
    json.dump(summary, open(os.path.join(out, "summary.json"), "w"), indent=2)
    print("\n".join(L))
    for f in failures:
        print("exp6_tracking: BOUND VIOLATED: " + f, file=sys.stderr)
    return 1 if failures else 0


def frame_step(ref):
    ks = sorted(ref)
    return ks[1] - ks[0] if len(ks) > 1 else 0


def main():
    return run_subcommand(__doc__, {"letterbox-pts": cmd_letterbox_pts, "report": cmd_report})


if __name__ == "__main__":
    sys.exit(main())
