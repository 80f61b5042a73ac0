#!/usr/bin/env bash
# Experiment 2 of the paper (section 6.2, figure 10): fitting performance on IMM with 100, 75,
# 50 and 25 % of the persons in training, 2.5D algorithms (NFA, ENFA, SFA, ESFA) against the 2D
# AAM baselines (PO 2D, SIC 2D), the combined 2D+3D AAM (PO 2D+3D, SIC 2D+3D) and, when its rows
# are at hand, OpenCV's FacemarkAAM.
#
#   scripts/eval/exp2_imm.sh [--quick] [OUT_DIR]
#
# Splits (fixed, the same as scripts/eval/opencv_aam_imm.sh): train on the first persons,
# 100 % = 01-30, 75 % = 01-23, 50 % = 01-15, 25 % = 01-08, all six images of each. For each split
# a 2.5D model (aam25d-build --multiview, views 1,3,4,5) and a 2D AAM (aam25d-build --2d --nrsfm:
# its 3D shapes recovered from the same training shapes by NRSfM, for the 2D+3D rows) of the
# same images; every one of the 180 images is fitted from the automatic start with po2d, sic2d,
# po2d3d, sic2d3d, nfa, enfa, sfa, esfa and --max-iterations ITERATIONS (default 100: the tool's 40
# stops SFA/NFA/SIC early on real data). Test sets: "all" (the 180 images, figure 10 a-d) and
# "unseen" (the all-set rows of the persons outside the training set, e-g).
# --quick: a 2.5D and a 2D model of persons 01-05 (fraction label 17, i.e. 5 of 30 persons),
# tested on persons 01-03 (seen) and 26-27 (unseen) with esfa, sfa, po2d, sic2d, sic2d3d; asserts the
# bounds measured for it (see the assert line below and docs/results/exp2-imm.md).
#
# OpenCV FacemarkAAM rows (algorithm opencv-aam, same CSV columns): OPENCV_CSV=FILE, else
# OUT_DIR/opencv-aam/opencv_aam.csv when it exists, else scripts/eval/opencv_aam_imm.sh is run
# into OUT_DIR/opencv-aam when OPENCV=1. Only rows of this run's fractions are merged.
#
# Environment: BIN (aam25d-build, aam25d-fit; default build/bin), AAM25D_DATA, ITERATIONS,
# FRACTIONS and ALGOS (full runs: a subset, space separated, e.g. FRACTIONS="100 50"),
# JOBS (fit processes at a time, default 1; each fit is single-threaded), RESUME=1 (keep models
# and fit folders a previous run finished in OUT_DIR), PYTHON (a python3 with matplotlib).
# Outputs in OUT_DIR (default ${TMPDIR:-/tmp}/aam25d-exp2-imm[-quick]): exp2_imm.csv
# (algorithm,fraction,test_set,image,rms_px,status,iterations,seconds), exp2-imm-all.png,
# exp2-imm-unseen.png, summary.md, models/, fits/FRACTION/ALG/, commands.txt, timings.tsv,
# machine.txt, logs/.
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
eval_init exp2-imm "$@"

require_tools aam25d-build aam25d-fit
require_data imm
ITERATIONS=${ITERATIONS:-100}
JOBS=${JOBS:-1}
RESUME=${RESUME:-0}
PY=("$PYTHON" "$ROOT/scripts/eval/exp2_imm.py")

if [[ $QUICK == 1 ]]; then
  FRACTIONS=(17)
  ALGOS=(esfa sfa po2d sic2d sic2d3d)
  TEST_PERSONS=(01 02 03 26 27)
else
  read -r -a FRACTIONS <<<"${FRACTIONS:-100 75 50 25}"
  read -r -a ALGOS <<<"${ALGOS:-po2d sic2d po2d3d sic2d3d nfa enfa sfa esfa}"
  mapfile -t TEST_PERSONS < <(persons 1 30)
fi
# last_person FRACTION: the training set is persons 01..that.
last_person() { case $1 in 100) echo 30 ;; 75) echo 23 ;; 50) echo 15 ;; 25) echo 8 ;; 17) echo 5 ;; esac; }

rm -rf "$OUT/test"
link_persons "$OUT/test" "${TEST_PERSONS[@]}"
mkdir -p "$OUT/models" "$OUT/fits" "$OUT/csv"
echo "iterations $ITERATIONS, jobs $JOBS, algorithms ${ALGOS[*]}, fractions ${FRACTIONS[*]}" \
  >>"$OUT/machine.txt"

# fit_one FRACTION ALG MODEL: all test images, from the detector; FIT.ok marks a finished folder.
fit_one() {
  local f=$1 a=$2 model=$3 dir=$OUT/fits/$1/$2
  rm -rf "$dir" "$dir.ok"
  run "fit_${f}_$a.log" "$BIN/aam25d-fit" --model "$model" --algorithm "$a" \
    --max-iterations "$ITERATIONS" "$OUT/test" -o "$dir"
  touch "$dir.ok"
}

for f in "${FRACTIONS[@]}"; do
  n=$(last_person "$f")
  m25=$OUT/models/model25_$f.aam25d
  m2d=$OUT/models/model2d_$f.aam25d
  part_start "models_$f"
  if [[ $RESUME != 1 || ! -f $m25 || ! -f $m2d ]]; then
    rm -rf "$OUT/train_$f"
    mapfile -t train_persons < <(persons 1 "$n")
    link_persons "$OUT/train_$f" "${train_persons[@]}"
    run "build25_$f.log" "$BIN/aam25d-build" --multiview "$OUT/train_$f" --views 1,3,4,5 -o "$m25"
    run "build2d_$f.log" "$BIN/aam25d-build" --2d "$OUT/train_$f" --nrsfm -o "$m2d"
  fi
  part_end "models_$f"
  part_start "fits_$f"
  for a in "${ALGOS[@]}"; do
    [[ $RESUME == 1 && -f $OUT/fits/$f/$a.ok ]] && continue
    model=$m25
    is_2d_algorithm "$a" && model=$m2d
    while [[ $(jobs -rp | wc -l) -ge $JOBS ]]; do wait -n || true; done
    fit_one "$f" "$a" "$model" &
  done
  wait
  for a in "${ALGOS[@]}"; do
    [[ -f $OUT/fits/$f/$a.ok ]] || { echo "FAILED: fits of $a, $f % (see $OUT/logs/fit_${f}_$a.log)" >&2; exit 1; }
  done
  part_end "fits_$f"
done

# ------------------------------------------------------------------------------------------
part_start csv
CSV=$OUT/exp2_imm.csv
args=()
for f in "${FRACTIONS[@]}"; do
  for a in "${ALGOS[@]}"; do args+=("$a:$f:$(last_person "$f")=$OUT/fits/$f/$a"); done
done
OPENCV_CSV=${OPENCV_CSV:-}
if [[ -z $OPENCV_CSV && -f $OUT/opencv-aam/opencv_aam.csv ]]; then
  OPENCV_CSV=$OUT/opencv-aam/opencv_aam.csv
elif [[ -z $OPENCV_CSV && ${OPENCV:-0} == 1 ]]; then
  quick_arg=()
  [[ $QUICK == 1 ]] && quick_arg=(--quick)
  run opencv_aam.log bash "$ROOT/scripts/eval/opencv_aam_imm.sh" "${quick_arg[@]}" "$OUT/opencv-aam"
  OPENCV_CSV=$OUT/opencv-aam/opencv_aam.csv
fi
merge=()
[[ -z $OPENCV_CSV ]] || merge=(--merge "$OPENCV_CSV")
"${PY[@]}" csv --gt "$DATA/imm" -o "$CSV" "${merge[@]}" "${args[@]}"
part_end csv

part_start report
asserts=()
if [[ $QUICK == 1 ]]; then
  # Bounds the quick set supports with a margin (measured on build 83b5923+, 100 iterations:
  # ESFA 18/18 seen, 8/12 unseen, 26/30 all against PO 2D 22/30; docs/results/exp2-imm.md).
  # With the coarse-to-fine levels (issue 14, 67ebd95+) PO 2D catches up on these 30 images:
  # ESFA 18/18 seen, 7/12 unseen, 25/30 all, PO 2D 25/30 too (median 4.96 against 4.33 px).
  # Asserted: ESFA at most one image behind PO 2D.
  asserts=(--assert-at-least esfa,17,seen,0.8 --assert-at-least esfa,17,unseen,0.4
    --assert-better esfa,po2d,17,all,-0.034)
fi
"${PY[@]}" report --csv "$CSV" --out "$OUT" --machine "$OUT/machine.txt" \
  --iterations "$ITERATIONS" --quick "$QUICK" "${asserts[@]}"
part_end report
echo "results in $OUT (summary.md, exp2_imm.csv)" >&2
