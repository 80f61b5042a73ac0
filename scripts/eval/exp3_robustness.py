#!/usr/bin/env python3
"""Experiment 3 (paper section 6.3, figure 11): plots and tables of aam25d-eval-robustness's CSV.

  exp3_robustness.py CSV [--out DIR] [--frames DIR] [--machine FILE] [--check "..."]...

Writes to DIR (default: the CSV's folder): exp3_robustness.png (RMS px vs angle, panels roll /
pitch / yaw, no occlusion), exp3_robustness_occluded.png (with the block), exp3_rotation_error.png,
exp3_frames.png (from --frames: the renders at 0, +-30, +-60, +-90 deg with the fitted landmarks)
and summary.md. Checks (exit status 1 with a message when one fails):
  "max_rms ALG AXIS OCC DEG BOUND"   worst RMS within |angle| <= DEG stays under BOUND px
                                     (AXIS "all": every axis)
  "better_mean A B OCC DEG"          A's mean RMS over all axes, |angle| <= DEG, is below B's
"""
import argparse
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import plotlib  # noqa: E402

AXES = ["roll", "pitch", "yaw"]
CONVERGED_PX = 3.0  # "the fit stays under 3 px"
YCLIP = 20.0
RANGES = [30, 60, 90]


def rms(row):
    v = float(row["rms_px"])
    return v if math.isfinite(v) else math.inf


def series(rows, alg, axis, occ):
    pts = sorted((int(r["angle_deg"]), rms(r), float(r["rotation_error_deg"]))
                 for r in rows if r["algorithm"] == alg and r["axis"] == axis
                 and r["occlusion"] == occ)
    return pts


def tracked_range(pts, bound=CONVERGED_PX):
    """Widest a such that every frame with 0 <= angle <= a (and, separately, -a <= angle <= 0)
    stays under `bound`: the half-sequences are tracked outwards from 0, so the first failure
    ends the range. Returns (lo, hi)."""
    hi = lo = None
    for a, e, _ in sorted(p for p in pts if p[0] >= 0):
        if e > bound:
            break
        hi = a
    for a, e, _ in sorted((p for p in pts if p[0] <= 0), reverse=True):
        if e > bound:
            break
        lo = a
    return lo, hi


def mean_within(pts, deg):
    vals = [min(e, 1e6) for a, e, _ in pts if abs(a) <= deg]
    return sum(vals) / len(vals) if vals else math.nan


def fmt(x):
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "-"
    if isinstance(x, float) and x >= 1000:
        return ">999"
    return f"{x:.2f}" if isinstance(x, float) else str(x)


def save_small(fig, path):
    """Saves a PNG quantised to a 256-colour palette: these plots hold few colours, and the
    copies in docs/results stay well under 150 KB."""
    fig.savefig(path)
    plotlib.plt.close(fig)
    from PIL import Image  # matplotlib's own dependency
    with Image.open(path) as im:
        small = im.convert("RGB").quantize(256)
    small.save(path, optimize=True)


def plot_rms(rows, algs, occ, path, title):
    fig, axes = plotlib.plt.subplots(1, 3, figsize=(13.5, 4.2), dpi=80, sharey=True)
    for ax, axis in zip(axes, AXES):
        for alg in algs:
            pts = series(rows, alg, axis, occ)
            if pts:
                plotlib.line(ax, alg, [p[0] for p in pts], [min(p[1], YCLIP * 1.5) for p in pts],
                             markevery=max(1, len(pts) // 12))
        ax.set_ylim(0, YCLIP)
        ax.axhline(CONVERGED_PX, color="k", linewidth=0.8, linestyle=":")
        ax.set_title(f"{axis}", fontsize=11)
        ax.set_xlabel(f"{axis} angle (deg)")
        ax.grid(True, alpha=0.3)
    axes[0].set_ylabel("2D point RMS (px), clipped at %g" % YCLIP)
    fig.suptitle(title, fontsize=11, x=0.01, ha="left")
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="upper right", fontsize=8, ncol=len(algs) // 2 or 1)
    fig.tight_layout(rect=(0, 0, 1, 0.93))
    save_small(fig, path)


def plot_rotation(rows, algs, path):
    occs = [o for o in ("none", "block") if any(r["occlusion"] == o for r in rows)]
    fig, axes = plotlib.plt.subplots(len(occs), 3, figsize=(13.5, 3.6 * len(occs)), dpi=80,
                                     sharey=True, squeeze=False)
    for i, occ in enumerate(occs):
        for ax, axis in zip(axes[i], AXES):
            for alg in algs:
                pts = series(rows, alg, axis, occ)
                if pts:
                    plotlib.line(ax, alg, [p[0] for p in pts], [min(p[2], 45) for p in pts],
                                 markevery=max(1, len(pts) // 12))
            ax.set_ylim(0, 30)
            ax.set_title(f"{axis}, occlusion: {occ}", fontsize=10)
            ax.set_xlabel(f"{axis} angle (deg)")
            ax.grid(True, alpha=0.3)
        axes[i][0].set_ylabel("rotation error (deg)")
    handles, labels = axes[0][0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="upper right", fontsize=8, ncol=len(algs))
    fig.tight_layout(rect=(0, 0, 1, 0.95))
    save_small(fig, path)


def plot_frames(frames_dir, path):
    import matplotlib.image as mpimg
    angles = [a for a in (-90, -60, -30, 0, 30, 60, 90)
              if any(os.path.exists(os.path.join(frames_dir, f"{x}_{o}_{a}.png"))
                     for x in AXES for o in ("none", "block"))]
    grid = []
    for occ in ("none", "block"):
        for axis in AXES:
            files = [os.path.join(frames_dir, f"{axis}_{occ}_{a}.png") for a in angles]
            if any(os.path.exists(f) for f in files):
                grid.append((f"{axis}, {occ}", files))
    if not grid:
        return False
    fig, axes = plotlib.plt.subplots(len(grid), len(angles), figsize=(1.3 * len(angles),
                                     1.4 * len(grid)), dpi=80, squeeze=False)
    for i, (label, files) in enumerate(grid):
        for j, f in enumerate(files):
            ax = axes[i][j]
            ax.set_xticks([])
            ax.set_yticks([])
            if os.path.exists(f):
                ax.imshow(mpimg.imread(f))
            if i == 0:
                ax.set_title(f"{angles[j]:+d}°", fontsize=8)
            if j == 0:
                ax.set_ylabel(label, fontsize=7)
    fig.tight_layout(pad=0.2)
    save_small(fig, path)
    return True


def run_check(rows, spec):
    f = spec.split()
    if f[0] == "max_rms" and len(f) == 6:
        alg, axis, occ, deg, bound = f[1], f[2], f[3], int(f[4]), float(f[5])
        pts = [p for ax in (AXES if axis == "all" else [axis])
               for p in series(rows, alg, ax, occ) if abs(p[0]) <= deg]
        if not pts:
            return f"check '{spec}': no rows for {alg} {axis} {occ}"
        worst = max(p[1] for p in pts)
        ok = worst < bound
        msg = f"{alg} {axis} occlusion={occ} |a|<={deg}: worst RMS {worst:.2f} px (bound {bound})"
    elif f[0] == "better_mean" and len(f) == 5:
        a, b, occ, deg = f[1], f[2], f[3], int(f[4])
        ma = [mean_within(series(rows, a, ax, occ), deg) for ax in AXES]
        mb = [mean_within(series(rows, b, ax, occ), deg) for ax in AXES]
        ma = [x for x in ma if not math.isnan(x)]
        mb = [x for x in mb if not math.isnan(x)]
        if not ma or not mb:
            return f"check '{spec}': no rows for {a} or {b} with occlusion={occ}"
        va, vb = sum(ma) / len(ma), sum(mb) / len(mb)
        ok = va < vb
        msg = f"occlusion={occ} |a|<={deg}: mean RMS {a} {va:.2f} px vs {b} {vb:.2f} px"
    else:
        return f"check '{spec}': expected 'max_rms ALG AXIS OCC DEG BOUND' or " \
               "'better_mean A B OCC DEG'"
    print(("ok:     " if ok else "FAILED: ") + msg)
    return None if ok else "bound violated: " + msg


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("csv")
    ap.add_argument("--out")
    ap.add_argument("--frames")
    ap.add_argument("--machine")
    ap.add_argument("--check", action="append", default=[])
    args = ap.parse_args()
    out = args.out or os.path.dirname(os.path.abspath(args.csv))
    rows = plotlib.read_csv(args.csv)
    if not rows:
        sys.exit(f"{args.csv}: no rows")
    algs = list(dict.fromkeys(r["algorithm"] for r in rows))
    occs = list(dict.fromkeys(r["occlusion"] for r in rows))
    max_angle = max(abs(int(r["angle_deg"])) for r in rows)
    angles = sorted({int(r["angle_deg"]) for r in rows})
    step = min(b - a for a, b in zip(angles, angles[1:])) if len(angles) > 1 else 0

    pngs = []
    for occ, name, title in (("none", "exp3_robustness.png", "no occlusion"),
                             ("block", "exp3_robustness_occluded.png",
                              "striped block over a quarter of the face")):
        if occ in occs:
            plot_rms(rows, algs, occ, os.path.join(out, name),
                     f"RMS vs head rotation, tracked from frontal:\n{title}")
            pngs.append(name)
    plot_rotation(rows, algs, os.path.join(out, "exp3_rotation_error.png"))
    pngs.append("exp3_rotation_error.png")
    if args.frames and plot_frames(args.frames, os.path.join(out, "exp3_frames.png")):
        pngs.append("exp3_frames.png")

    md = ["# Experiment 3: robustness to head rotation and occlusion (section 6.3, figure 11)", ""]
    if args.machine and os.path.exists(args.machine):
        md += [open(args.machine).read().strip(), ""]
    md += [f"{len(algs)} algorithms, +-{max_angle} deg in {step}-degree steps, "
           f"{len(rows)} fits. Tracked range: the widest angles reached from 0 with every frame "
           f"under {CONVERGED_PX:g} px RMS (each half-sequence tracked outwards from frontal).", ""]
    ranges = [r for r in RANGES if r <= max_angle] or [max_angle]
    for occ in occs:
        md += [f"## Occlusion: {occ}", "",
               f"Tracked range (deg) under {CONVERGED_PX:g} px:", "",
               "| algorithm | " + " | ".join(AXES) + " |", "|---|" + "---|" * len(AXES)]
        for alg in algs:
            cells = []
            for axis in AXES:
                lo, hi = tracked_range(series(rows, alg, axis, occ))
                cells.append("fails at 0" if lo is None or hi is None else f"{lo}..{hi}")
            md.append(f"| {alg} | " + " | ".join(cells) + " |")
        md += ["", "Mean RMS (px) over \\|a\\| <= D:", "",
               "| algorithm | " + " | ".join(f"{a} {d}" for a in AXES for d in ranges) + " |",
               "|---|" + "---|" * (len(AXES) * len(ranges))]
        for alg in algs:
            cells = [fmt(mean_within(series(rows, alg, axis, occ), d))
                     for axis in AXES for d in ranges]
            md.append(f"| {alg} | " + " | ".join(cells) + " |")
        md.append("")
    md += ["Plots: " + ", ".join(pngs), ""]

    failures = [m for m in (run_check(rows, c) for c in args.check) if m]
    if args.check:
        md += ["## Checks", ""] + [f"- {c}" for c in args.check] + [""]
        md += ["All checks passed." if not failures else "FAILED:\n" + "\n".join(failures), ""]
    with open(os.path.join(out, "summary.md"), "w") as f:
        f.write("\n".join(md))
    if failures:
        for m in failures:
            print(m, file=sys.stderr)
        sys.exit(1)


if __name__ == "__main__":
    main()
