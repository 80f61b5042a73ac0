#!/usr/bin/env bash
# OpenCV's 2D AAM (cv::face::FacemarkAAM) as an outside peer on IMM, on the splits of
# experiment 2 (paper section 6.2, figure 10).
# usage: scripts/eval/opencv_aam_imm.sh [--quick] [OUT]
# For each training fraction (100 % = persons 01-30, 75 % = 01-23, 50 % = 01-15, 25 % = 01-08,
# all six images each) trains FacemarkAAM on the 58 IMM landmarks and fits all 180 images from
# the Viola-Jones detection. FacemarkAAM's fit is deterministic, so the "unseen" rows are the
# "all" rows of the persons outside the training set (not a second fit).
# Writes OUT/opencv_aam.csv (algorithm,fraction,test_set,image,rms_px,status,iterations,seconds),
# OUT/summary.md (share within 7.5 px, median RMS, time per fit, training time), OUT/cumulative.png
# and the models OUT/models/opencv_aam_FRACTION.yaml.
# --quick: the 25 % model, fitted on persons 01-03 (seen) and 09-10 (unseen); asserts a row per
# test image and that some seen image converges within 7.5 px.
# Model: FacemarkAAM::Params scales {2} (the texture frame at half the training faces' size,
# ~6k pixels; the tutorial's speed option), max_m = training images - 2, max_n 136; fitting:
# n_iter 50, m 200, n 10 (OpenCV's defaults). Tools from $BIN (default build/bin);
# TRAIN_ARGS (default "--scales 2") / FIT_ARGS set the driver's options.
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
eval_init opencv-aam-imm "$@"

TOOL=$BIN/aam25d-eval-opencv-aam
[[ -x $TOOL ]] || { echo "missing $TOOL (build target aam25d-eval-opencv-aam)" >&2; exit 1; }
read -r -a train_args <<<"${TRAIN_ARGS---scales 2}"
read -r -a fit_args <<<"${FIT_ARGS:-}"

CSV=$OUT/opencv_aam.csv
mkdir -p "$OUT/models" "$OUT/csv"
echo "algorithm,fraction,test_set,image,rms_px,status,iterations,seconds" >"$CSV.tmp"

if [[ $QUICK == 1 ]]; then
  fractions=(25)
  test_persons=(01 02 03 09 10)
else
  fractions=(100 75 50 25)
  mapfile -t test_persons < <(persons 1 30)
fi
rm -rf "$OUT/test"
link_persons "$OUT/test" "${test_persons[@]}"

last_person() { case $1 in 100) echo 30 ;; 75) echo 23 ;; 50) echo 15 ;; 25) echo 8 ;; esac; }

for f in "${fractions[@]}"; do
  n=$(last_person "$f")
  rm -rf "$OUT/train_$f"
  mapfile -t train_persons < <(persons 1 "$n")
  link_persons "$OUT/train_$f" "${train_persons[@]}"
  part_start "train_$f"
  run "train_$f.log" "$TOOL" train --out "$OUT/models/opencv_aam_$f.yaml" \
    "${train_args[@]}" "$OUT/train_$f"
  part_end "train_$f"
  part_start "fit_$f"
  run "fit_$f.log" "$TOOL" fit --model "$OUT/models/opencv_aam_$f.yaml" \
    --csv "$OUT/csv/fit_$f.csv" --fraction "$f" --test-set all "${fit_args[@]}" "$OUT/test"
  part_end "fit_$f"
  # all rows, then the unseen persons (> n) again as test_set unseen (100 % has none).
  tail -n +2 "$OUT/csv/fit_$f.csv" >>"$CSV.tmp"
  if [[ $n -lt 30 ]]; then
    tail -n +2 "$OUT/csv/fit_$f.csv" |
      awk -F, -v OFS=, -v n="$n" '{ if (substr($4, 1, 2) + 0 > n) { $3 = "unseen"; print } }' \
        >>"$CSV.tmp"
  fi
done
mv "$CSV.tmp" "$CSV"

"$PYTHON" - "$OUT" "$QUICK" "$ROOT" <<'EOF'
import os, statistics, sys
sys.path.insert(0, os.path.join(sys.argv[3], "scripts", "eval"))
out, quick = sys.argv[1], sys.argv[2] == "1"
import plotlib

rows = plotlib.read_csv(os.path.join(out, "opencv_aam.csv"))
# Training time: FacemarkAAM::training() itself (the driver's log), and the whole step
# (image reading and the detector runs for the box relation included; timings.tsv).
train_s = {}
with open(os.path.join(out, "timings.tsv")) as f:
    for line in f.read().splitlines()[1:]:
        part, sec = line.split("\t")
        if part.startswith("train_"):
            own = "-"
            with open(os.path.join(out, "logs", part + ".log")) as log:
                for l in log:
                    if l.strip().startswith("training time"):
                        own = l.split()[2]
            train_s[part[6:]] = "%s (%s)" % (own, sec)
paper = {"100": (28.7, 56.2), "75": (27.1, 50.4), "50": (23.8, 39.6), "25": (13.6, 23.3)}
groups = {}
for r in rows:
    groups.setdefault((r["fraction"], r["test_set"]), []).append(r)
lines = ["| train | test set | images | no face | failed | within 7.5 px | median RMS (px) "
         "| time per fit (s) | training (s): FacemarkAAM (step) | paper PO 2D / SIC 2D |",
         "|---|---|---|---|---|---|---|---|---|---|"]
order = sorted(groups, key=lambda k: (-int(k[0]), k[1] != "all"))
for key in order:
    g = groups[key]
    rms = [float(r["rms_px"]) for r in g if r["rms_px"]]
    sec = [float(r["seconds"]) for r in g if r["seconds"]]
    within = sum(1 for x in rms if x <= 7.5)
    p = paper.get(key[0]) if key[1] == "all" and not quick else None
    lines.append("| %s %% | %s | %d | %d | %d | %.1f %% (%d) | %s | %s | %s | %s |" % (
        key[0], key[1], len(g), sum(r["status"] == "no_face" for r in g),
        sum(r["status"] == "failed" for r in g), 100.0 * within / len(g), within,
        "%.2f" % statistics.median(rms) if rms else "-",
        "%.2f" % statistics.median(sec) if sec else "-", train_s.get(key[0], "-"),
        "%.1f / %.1f" % p if p else "-"))
with open(os.path.join(out, "machine.txt")) as f:
    machine = f.read().strip()
with open(os.path.join(out, "summary.md"), "w") as f:
    f.write("# OpenCV FacemarkAAM on IMM%s\n\n" % (" (quick)" if quick else ""))
    f.write("Share within 7.5 px counts every test image (no face / failed count as misses); "
            "median RMS is over the fitted images; time per fit is the median fitConfig call. "
            "Unseen rows are the all-set fits of the persons outside the training set.\n\n")
    f.write("\n".join(lines) + "\n\nMachine: %s\n" % machine)

fig, axes = plotlib.plt.subplots(1, 2, figsize=(10, 4), dpi=110)
for ax, ts in zip(axes, ("all", "unseen")):
    for key in order:
        if key[1] != ts:
            continue
        g = groups[key]
        rms = sorted(float(r["rms_px"]) for r in g if r["rms_px"])
        xs = [0.25 * i for i in range(0, 81)]
        ys = [100.0 * sum(1 for v in rms if v <= x) / len(g) for x in xs]
        colour = {"100": "#1f77b4", "75": "#ff7f0e", "50": "#2ca02c", "25": "#d62728"}.get(key[0])
        ax.plot(xs, ys, label="train %s %%" % key[0], linewidth=1.4, color=colour)
    ax.axvline(7.5, color="#888888", linestyle="--", linewidth=1)
    ax.set_title("FacemarkAAM, test: %s" % ("all 180 images" if ts == "all" else "unseen persons"),
                 fontsize=11)
    ax.set_xlabel("point RMS (px)")
    ax.set_ylabel("images (%)")
    ax.set_ylim(0, 100)
    ax.grid(True, alpha=0.3)
plotlib.save(fig, os.path.join(out, "cumulative.png"))
print("\n".join(lines))
EOF

if [[ $QUICK == 1 ]]; then
  # Robust checks only: one row per test image, and FacemarkAAM converges on some seen image.
  expected=$(find "$OUT/test" -name '*.jpg' | wc -l)
  got=$(awk -F, '$3 == "all"' "$CSV" | wc -l)
  [[ $got == "$expected" ]] || { echo "FAIL: $got CSV rows for $expected test images" >&2; exit 1; }
  seen_ok=$(awk -F, '$3 == "all" && $5 != "" && $5 <= 7.5 && substr($4, 1, 2) + 0 <= 8' "$CSV" | wc -l)
  [[ $seen_ok -ge 1 ]] || { echo "FAIL: no seen test image within 7.5 px" >&2; exit 1; }
  echo "quick OK: $got rows, $seen_ok seen images within 7.5 px"
fi
echo "wrote $CSV and $OUT/summary.md"
