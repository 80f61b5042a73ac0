#!/usr/bin/env python3
"""Experiment 8 (multi-view fitting on a calibrated rig): rows, tables, plot.

  collect-synthetic --truth TRUTH.json --out ROWS.csv DIR
      the fits DIR/fit_ALG_VIEWS/*.json of synthetic held-out faces against the generator's
      exact 3D landmarks (camera 1's frame, all 68 points).
  collect --rig RIG.yml --lm DIR --out ROWS.csv FOLD_DIR...
      the fits FOLD/fit_ALG_VIEWS/*.json (VIEWS: 3views, 2views, 1view) of the held-out UTwente
      frames against the stereo triangulation of the same frame's dlib landmarks (experiment
      4's reference: every camera that holds the frame); 3D over the inner 51 points in camera
      1's frame, 2D RMS over all 68 in the left image.
  report --out DIR [--quick 0|1] [--machine F] [--timings F] [--calib-log F]
         [--max-rig-abs MM] [--max-rig-rms2d PX] ROWS.csv
      multiview.csv, summary.md, exp8-multiview.png; with --max-* bounds, checks the means over
      the rig fits (3views and 2views) and exits 1 when one is exceeded or a rig fit found no
      face.
"""
import csv
import os
import statistics
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import exp4_shape3d as exp4  # noqa: E402
from evalutil import option, mean, std, run_subcommand  # noqa: E402

VIEW_ORDER = ["3views", "2views", "1view"]
VIEW_LABEL = {
    "utwente": {"3views": "left + middle + right", "2views": "left + right", "1view": "left alone"},
    "synthetic": {"3views": "cameras 1 + 2 + 3", "2views": "cameras 1 + 3",
                  "1view": "camera 1 alone"},
}
SET_TITLE = {
    "synthetic": "synthetic faces not in the model against the generator's 3D landmarks (all 68)",
    "utwente": "UTwente held-out frames against their stereo triangulation (inner 51 points)",
}
FIELDS = exp4.FIELDS + ["views", "size_fitted"]
TARGET_MM = 3.0  # issue 16: absolute RMS at most 3 mm (median)


def cmd_collect(args):
    cams = exp4.read_rig(option(args, "--rig"))
    lm_dir = option(args, "--lm")
    out = option(args, "--out")
    cache, rows = {}, []
    for fold in args:
        for alg, views, d in exp4.fit_dirs(fold):
            for r in exp4.load_fits(d):
                stem = os.path.splitext(os.path.basename(r["image"]))[0]
                subject = stem.split("_")[0]
                row = exp4.base_row(r, "utwente", subject, alg, views, os.path.basename(fold))
                row["image"] = stem
                row["views"] = views
                row["points"] = "inner51"
                row["size_fitted"] = r.get("size_ratio", "")
                if r["status"] != "no_face":
                    tri = exp4.triangulated_frame(cams, lm_dir, subject,
                                                  exp4.frame_number(stem), cache)
                    row.update(exp4.shape_errors(r["shape_camera_mm"], tri["points"],
                                                 exp4.IBUG_INNER))
                    row["rms2d_px"] = exp4.rms2d(r["landmarks"], tri["camera1_pts"])
                    row["rms2d_inner_px"] = exp4.rms2d(r["landmarks"], tri["camera1_pts"],
                                                       exp4.IBUG_INNER)
                rows.append(row)
    if not rows:
        raise SystemExit("collect: no fits found")
    exp4.write_rows(out, rows, FIELDS)
    print("collect: %d fits, %d reference frames -> %s" % (len(rows), len(cache), out))


def cmd_collect_synthetic(args):
    """Experiment 4's synthetic rows (all 68 points against the generator's 3D landmarks), the
    fit folders' last part as the views."""
    out = option(args, "--out")
    tmp = out + ".exp4.csv"
    exp4.cmd_collect_synthetic(args + ["--out", tmp])
    rows = read_rows(tmp)
    os.remove(tmp)
    for r in rows:
        r["views"] = r["init"]
    exp4.write_rows(out, rows, FIELDS)


def read_rows(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def config_key(r):
    return (exp4.alg_key(r["algorithm"]), VIEW_ORDER.index(r["views"]))


def table(rows):
    groups = {}
    for r in rows:
        groups.setdefault((r["algorithm"], r["views"]), []).append(r)
    out = ["| algorithm | views | fits | no face | absolute mm (eq. 50) | median | within %g mm | "
           "centred mm | median | size ratio | depth offset mm | 2D RMS px median | time ms "
           "median |" % TARGET_MM, "|---" * 13 + "|"]
    for key in sorted(groups, key=lambda k: config_key({"algorithm": k[0], "views": k[1]})):
        g = groups[key]
        ok = [r for r in g if r["status"] != "no_face"]
        a = exp4.values(ok, "err3d_mm")
        within = sum(x <= TARGET_MM for x in a)
        t = exp4.values(ok, "time_ms")
        out.append("| %s | %s | %d | %d | %s | %s | %d of %d | %s | %s | %s | %s | %s | %s |" % (
            key[0].upper(), VIEW_LABEL[g[0]["set"]][key[1]], len(g), len(g) - len(ok), exp4.ms(a),
            exp4.med(a, 2), within, len(g), exp4.ms(exp4.values(ok, "err3d_centred_mm")),
            exp4.med(exp4.values(ok, "err3d_centred_mm"), 2),
            exp4.ms(exp4.values(ok, "size_ratio"), 3),
            exp4.ms(exp4.values(ok, "depth_offset_mm")),
            exp4.med(exp4.values(ok, "rms2d_px"), 2), exp4.med(t, 0)))
    return "\n".join(out)


def plot(rows, path):
    """Absolute and centred errors per set, algorithm and rig, one box each (log scale: a lost
    fit is hundreds of mm off), with the issue's 3 mm target."""
    import plotlib
    algs = sorted({r["algorithm"] for r in rows}, key=exp4.alg_key)
    sets = [s for s in ("synthetic", "utwente") if any(r["set"] == s for r in rows)]
    fig, grid = plotlib.plt.subplots(len(sets), 2, figsize=(9.0, 3.6 * len(sets)), dpi=100,
                                     squeeze=False)
    for row_axes, set_name in zip(grid, sets):
        plot_set([r for r in rows if r["set"] == set_name], algs, row_axes, plotlib)
        row_axes[0].set_title(SET_TITLE[set_name] + "\n" + row_axes[0].get_title(), fontsize=8)
    fig.suptitle("each triple: 3 views, 2 views, camera 1 alone (palest); whiskers 5-95 %",
                 fontsize=9)
    fig.tight_layout()
    fig.savefig(path)
    plotlib.plt.close(fig)


def plot_set(rows, algs, axes, plotlib):
    shades = {"3views": 1.0, "2views": 0.65, "1view": 0.3}
    for ax, metric, label in zip(axes, ("err3d_mm", "err3d_centred_mm"),
                                 ("eq. 50, absolute", "eq. 50, centroids removed")):
        data, pos, colours = [], [], []
        for i, a in enumerate(algs):
            for j, v in enumerate(VIEW_ORDER):
                x = exp4.values([r for r in rows if r["algorithm"] == a and r["views"] == v and
                                 r["status"] != "no_face"], metric)
                data.append(x if x else [float("nan")])
                pos.append(4 * i + j)
                colours.append((plotlib.style(a)[0], shades[v]))
        bp = ax.boxplot(data, positions=pos, widths=0.8, whis=(5, 95), patch_artist=True,
                        flierprops={"markersize": 2})
        for box, (c, alpha) in zip(bp["boxes"], colours):
            box.set_facecolor(c)
            box.set_alpha(alpha)
        for m in bp["medians"]:
            m.set_color("black")
        ax.axhline(TARGET_MM, color="black", linestyle="--", linewidth=1,
                   label="target: %g mm (median)" % TARGET_MM)
        ax.set_yscale("log")
        ax.set_xticks([4 * i + 1 for i in range(len(algs))])
        ax.set_xticklabels([a.upper() for a in algs], fontsize=8)
        ax.set_ylabel("3D RMS error, mm (log)")
        ax.set_title(label, fontsize=10)
        ax.grid(True, axis="y", alpha=0.3, which="both")
        ax.legend(fontsize=7)


def first_line(path, prefix):
    if not path or not os.path.exists(path):
        return ""
    for line in open(path):
        if line.startswith(prefix):
            return line.strip()
    return ""


def cmd_report(args):
    out = option(args, "--out")
    quick = option(args, "--quick", "0") == "1"
    machine = option(args, "--machine")
    timings = option(args, "--timings")
    calib = first_line(option(args, "--calib-log"), "overall RMS")
    bounds = {k: option(args, "--max-" + k)
              for k in ("rig-abs", "rig-rms2d", "synthetic-rig-abs")}
    rows = []
    for p in args:
        rows += read_rows(p)
    exp4.write_rows(os.path.join(out, "multiview.csv"), rows, FIELDS)
    plot(rows, os.path.join(out, "exp8-multiview.png"))
    L = ["# Experiment 8: fitting a calibrated rig's views at once%s" %
         (" (quick)" if quick else ""),
         "", "Default options (automatic start), 3D in camera 1's frame. Synthetic: faces not in "
         "the model against the generator's 3D landmarks, all 68 points. UTwente: held-out "
         "frames (leave-one-frame-out models) against the stereo triangulation of the same "
         "frame's dlib landmarks, inner 51 points.", ""]
    if machine and os.path.exists(machine):
        L += ["Machine: " + open(machine).read().strip(), ""]
    if calib:
        L += ["3-camera rig (left + right: its cameras 1 and 3): " + calib, ""]
    for set_name in ("synthetic", "utwente"):
        chosen = [r for r in rows if r["set"] == set_name]
        if chosen:
            L += ["**%s**" % SET_TITLE[set_name], "", table(chosen), ""]
    L += ["![multi-view](exp8-multiview.png)", ""]
    if timings and os.path.exists(timings):
        L += ["Timings (s): " + ", ".join(
            "%s %s" % tuple(line.split()) for line in open(timings).read().split("\n")[1:]
            if line.strip()), ""]
    failures = []
    for key, set_name, metric in (("rig-abs", "utwente", "err3d_mm"),
                                  ("rig-rms2d", "utwente", "rms2d_px"),
                                  ("synthetic-rig-abs", "synthetic", "err3d_mm")):
        if bounds[key] is None:
            continue
        rig = [r for r in rows if r["set"] == set_name and r["views"] in ("3views", "2views")]
        lost = [r for r in rig if r["status"] == "no_face"]
        m = mean(exp4.values(rig, metric))
        ok = not lost and m is not None and m <= float(bounds[key])
        L.append("bound %s: mean %s over %d rig fits (%d without a face), bound %s: %s" %
                 (key, exp4.fmt(m), len(rig), len(lost), bounds[key], "ok" if ok else "VIOLATED"))
        if not ok:
            failures.append(key)
    tmp = os.path.join(out, "summary.md.tmp")
    open(tmp, "w").write("\n".join(L) + "\n")
    os.replace(tmp, os.path.join(out, "summary.md"))
    print("\n".join(L))
    for f in failures:
        print("exp8_multiview: BOUND VIOLATED: " + f, file=sys.stderr)
    return 1 if failures else 0


def main():
    return run_subcommand(__doc__, {"collect": cmd_collect,
                                    "collect-synthetic": cmd_collect_synthetic,
                                    "report": cmd_report})


if __name__ == "__main__":
    sys.exit(main())
