#!/usr/bin/env bash
# Experiment 9 (issue 39): faces in the wild, scored by the 300-W convention (NME over the
# outer-eye-corner distance, AUC@0.08, failure = NME > 0.08 or no fit). Leave one collection out
# on wild68-train: for each of LFPW, HELEN and AFW, a 2D AAM (aam25d-build --2d, per feature
# type) of the other two collections' photographs fits the held-out one's with aam25d-fit's
# defaults (SIC 2D; the automatic start: dlib's points with their shape kept), from dlib's points
# at the mean shape (--start-shape off) and from the detector box alone (--init detector). dlib's
# own 68 points (aam25d-landmark) are the baseline on the same images. No image of a held-out
# collection is ever trained on.
#
#   scripts/eval/exp9_wild.sh [--quick] [OUT_DIR]
#
# --quick: AFW held out, every 14th of its photographs (24), a grey model of every 10th LFPW and
# HELEN photograph (168); asserts the bounds measured for it (see the assert line below).
# Environment: BIN, AAM25D_DATA, PYTHON; full runs take subsets (space separated): HELDOUT
# (default "lfpw helen afw"), FEATURES (default "grey igo dsift"), VARIANTS (default, shape-off,
# box), TRAIN_EVERY and TEST_EVERY (use every Nth photograph, default 1).
# Outputs in OUT_DIR (default ${TMPDIR:-/tmp}/aam25d-exp9-wild[-quick]): exp9_wild.csv
# (heldout,method,variant,image,nme,status,seconds,yaw_deg), summary.md, exp9-ced-HELDOUT.png,
# models/, fits/, logs/, commands.txt, timings.tsv, machine.txt.
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
eval_init exp9-wild "$@"

require_tools aam25d-build aam25d-fit aam25d-landmark
require_data wild68-train
WILD=$DATA/wild68-train
if [[ $QUICK == 1 ]]; then
  HELDOUT=(afw) FEATURES=(grey) VARIANTS=(default shape-off box) TRAIN_EVERY=10 TEST_EVERY=14
else
  read -r -a HELDOUT <<<"${HELDOUT-lfpw helen afw}"
  read -r -a FEATURES <<<"${FEATURES-grey igo dsift}"
  read -r -a VARIANTS <<<"${VARIANTS-default shape-off box}"
  TRAIN_EVERY=${TRAIN_EVERY:-1} TEST_EVERY=${TEST_EVERY:-1}
fi
variant_args() {
  case $1 in
    default) ;;
    shape-off) echo "--start-shape off" ;;
    box) echo "--init detector" ;;
  esac
}
# stems COLLECTION: the photographs' stems of one collection (lfpw_train_*, helen_train_*, afw_*).
stems() {
  local prefix=$1
  [[ $prefix == afw ]] || prefix+=_train
  find "$WILD" -maxdepth 1 -name "${prefix}_*.pts" -printf '%f\n' | sed 's/\.pts$//' | sort
}
# link_stems DIR EVERY STEM...: every EVERY-th photograph and its .pts, as symlinks.
link_stems() {
  local dir=$1 every=$2 i=0 s
  shift 2
  mkdir -p "$dir"
  for s in "$@"; do
    if ((i % every == 0)); then
      ln -sf "$WILD/$s.jpg" "$dir/"
      ln -sf "$WILD/$s.pts" "$dir/"
    fi
    i=$((i + 1))
  done
}
echo "held out ${HELDOUT[*]}, features ${FEATURES[*]}, variants ${VARIANTS[*]}, every" \
  "${TRAIN_EVERY}th training and ${TEST_EVERY}th test photograph" >>"$OUT/machine.txt"
mkdir -p "$OUT/models" "$OUT/fits"
specs=()
for h in "${HELDOUT[@]}"; do
  part_start "heldout_$h"
  train=() test=()
  for c in lfpw helen afw; do
    mapfile -t s < <(stems "$c")
    if [[ $c == "$h" ]]; then test+=("${s[@]}"); else train+=("${s[@]}"); fi
  done
  rm -rf "$OUT/train_$h" "$OUT/test_$h"
  link_stems "$OUT/train_$h" "$TRAIN_EVERY" "${train[@]}"
  link_stems "$OUT/test_$h" "$TEST_EVERY" "${test[@]}"
  # The held-out photographs' stems: the scorer's list, where a missing fit is a failure.
  find "$OUT/test_$h" -name '*.jpg' -printf '%f\n' | sed 's/\.jpg$//' | sort >"$OUT/test_$h.txt"
  d=$OUT/fits/$h
  rm -rf "$d" && mkdir -p "$d"
  run "${h}_dlib.log" "$BIN/aam25d-landmark" "$OUT/test_$h" -o "$d/dlib-out"
  mv "$d/dlib-out/test_$h" "$d/dlib" && rm -rf "$d/dlib-out"
  cp "$OUT/test_$h.txt" "$d/dlib/images.txt"
  specs+=("$h:dlib:-=$d/dlib")
  for f in "${FEATURES[@]}"; do
    m=$OUT/models/model2d_${h}_$f.aam25d
    run "build2d_${h}_$f.log" "$BIN/aam25d-build" --2d "$OUT/train_$h" --features "$f" -o "$m"
    for v in "${VARIANTS[@]}"; do
      fits=$d/sic2d-$f-$v
      # shellcheck disable=SC2046
      run "${h}_sic2d_${f}_$v.log" "$BIN/aam25d-fit" --model "$m" $(variant_args "$v") \
        "$OUT/test_$h" -o "$fits"
      cp "$OUT/test_$h.txt" "$fits/images.txt"
      specs+=("$h:sic2d-$f:$v=$fits")
    done
  done
  part_end "heldout_$h"
done

part_start report
asserts=()
if [[ $QUICK == 1 ]]; then
  # Measured on 24 AFW photographs against a grey model of 168 (see docs/results/exp9-wild.md):
  # dlib about 0.6; the default fit about 0.25 and the box start about 0.2. Asserted: dlib
  # above 0.45 (the scoring and the data are sound), the default fit above 0.15, and the kept
  # shape at most 0.03 below the mean-shape start.
  asserts=(--assert-auc dlib:-,0.45 --assert-auc sic2d-grey:default,0.15
    --assert-better sic2d-grey:default,sic2d-grey:shape-off,-0.03)
fi
"$PYTHON" "$ROOT/scripts/eval/exp9_wild.py" --gt "$WILD" --out "$OUT" "${asserts[@]}" "${specs[@]}"
part_end report
echo "results in $OUT (summary.md, exp9_wild.csv)" >&2
