"""Where IMM fits miss the jaw (issue 40): per image kind (IMM view 1-6), the share of images
within 7.5 px over the 58 points, the median per-image mean error of the 13 jaw points and of
the 45 others, and the jaw's error split into its part along the true jaw outline (tangential:
the point slid along the line) and across it (normal: the line itself missed), as medians of
the per-image mean absolute components; and the median distance of the true jaw points from
the fitted jaw polyline (how near the fitted outline runs, wherever its points sit on it).

  jaw_errors.py IMM_DIR FIT_DIR...

FIT_DIR holds IMAGE.pts files (aam25d-fit's output; searched one folder deep too), compared
with IMM_DIR/IMAGE.dat, both read as experiment 7's scorer reads them.
"""
import glob
import math
import os
import statistics
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from exp7_unseen import read_dat, read_pts  # noqa: E402

JAW = 13  # IMM's jaw: points 1-13


def segment_distance(p, a, b):
    ax, ay = b[0] - a[0], b[1] - a[1]
    length2 = ax * ax + ay * ay
    t = max(0.0, min(1.0, ((p[0] - a[0]) * ax + (p[1] - a[1]) * ay) / length2)) if length2 else 0
    return math.hypot(p[0] - a[0] - t * ax, p[1] - a[1] - t * ay)


def polyline_distance(p, line):
    return min(segment_distance(p, line[i], line[i + 1]) for i in range(len(line) - 1))


def image_row(truth, fit):
    errors = [math.dist(a, b) for a, b in zip(fit, truth)]
    along, across = [], []
    for k in range(JAW):
        a, b = truth[max(k - 1, 0)], truth[min(k + 1, JAW - 1)]
        length = math.dist(a, b)
        tx, ty = (b[0] - a[0]) / length, (b[1] - a[1]) / length
        dx, dy = fit[k][0] - truth[k][0], fit[k][1] - truth[k][1]
        along.append(abs(dx * tx + dy * ty))
        across.append(abs(-dx * ty + dy * tx))
    return {
        "rms": math.sqrt(sum(e * e for e in errors) / len(errors)),
        "jaw": statistics.mean(errors[:JAW]),
        "inner": statistics.mean(errors[JAW:]),
        "along": statistics.mean(along),
        "across": statistics.mean(across),
        "to_line": statistics.mean(polyline_distance(truth[k], fit[:JAW]) for k in range(JAW)),
    }


def report(imm, fits):
    rows = {}
    for path in sorted(glob.glob(os.path.join(fits, "*.pts")) +
                       glob.glob(os.path.join(fits, "*", "*.pts"))):
        stem = os.path.basename(path)[:-4]
        truth = os.path.join(imm, stem + ".dat")
        if not os.path.exists(truth):
            continue
        view = int(stem.split("-")[1][0])
        rows.setdefault(view, []).append(image_row(read_dat(truth), read_pts(path)))
    if not rows:
        raise SystemExit("jaw_errors: no IMM fits in %s" % fits)
    print("%s (%d images)" % (fits, sum(len(r) for r in rows.values())))
    print("| view | images | within 7.5 px | jaw | other points | jaw along | jaw across |"
          " truth to fitted jaw line |")
    print("|---|---|---|---|---|---|---|---|")
    every = [r for v in sorted(rows) for r in rows[v]]
    for label, rs in [(str(v), rows[v]) for v in sorted(rows)] + [("all", every)]:
        med = {key: statistics.median(r[key] for r in rs) for key in rs[0]}
        within = 100.0 * sum(r["rms"] < 7.5 for r in rs) / len(rs)
        print("| %s | %d | %.1f %% | %.2f | %.2f | %.2f | %.2f | %.2f |" % (
            label, len(rs), within, med["jaw"], med["inner"], med["along"], med["across"],
            med["to_line"]))


def main(argv):
    if len(argv) < 2:
        raise SystemExit(__doc__)
    for fits in argv[1:]:
        report(argv[0], fits)


if __name__ == "__main__":
    main(sys.argv[1:])
