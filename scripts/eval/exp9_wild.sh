#!/usr/bin/env bash
# Experiment 9 (issue 39): faces in the wild, scored by the 300-W convention (NME over the
# outer-eye-corner distance, AUC@0.08, failure = NME > 0.08 or no fit). Leave one collection out
# on wild68-train: for each of LFPW, HELEN and AFW, models of the other two collections'
# photographs, per feature type, fit the held-out one's:
#   - a 2D AAM (aam25d-build --2d), SIC 2D from aam25d-fit's default start (dlib's points with
#     their shape kept), from dlib's points at the mean shape (--start-shape off) and from the
#     detector box alone (--init detector);
#   - a 2.5D model as scripts/build_generic_model.sh builds it (aam25d-build --multiview on the
#     IMM images with dlib's 68 points, --photos on the training photographs), ESFA with the
#     defaults (dlib's shape kept and, from the model, its points as anchors), without the anchors
#     (--anchors off) and from the box alone.
# dlib's own 68 points (aam25d-landmark) are the baseline on the same images. No image of a
# held-out collection is ever trained on.
#
#   scripts/eval/exp9_wild.sh [--quick] [OUT_DIR]
#
# --quick: AFW held out, every 14th of its photographs (25), grey models of every 10th LFPW and
# HELEN photograph (168); asserts the bounds measured for it (see the assert line below).
# Environment: BIN, AAM25D_DATA, PYTHON; full runs take subsets (space separated): HELDOUT
# (default "lfpw helen afw"), FEATURES (default "grey igo dsift"), MODELS (default "2d 25d"),
# VARIANTS (2D: default, shape-off, box), VARIANTS25 (2.5D: default, anchors-off, box; also
# slide-off, the contour fixed: --contour-slide off),
# TRAIN_EVERY and TEST_EVERY (use every Nth photograph, default 1).
# Outputs in OUT_DIR (default ${TMPDIR:-/tmp}/aam25d-exp9-wild[-quick]): exp9_wild.csv
# (heldout,method,variant,image,nme,status,seconds,yaw_deg), summary.md, exp9-ced-HELDOUT.png,
# models/, fits/, logs/, commands.txt, timings.tsv, machine.txt.
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
eval_init exp9-wild "$@"

require_tools aam25d-build aam25d-fit aam25d-landmark
require_data wild68-train imm
WILD=$DATA/wild68-train
if [[ $QUICK == 1 ]]; then
  HELDOUT=(afw) FEATURES=(grey) MODELS=(2d 25d) VARIANTS=(default shape-off box)
  VARIANTS25=(default anchors-off box) TRAIN_EVERY=10 TEST_EVERY=14
else
  read -r -a HELDOUT <<<"${HELDOUT-lfpw helen afw}"
  read -r -a FEATURES <<<"${FEATURES-grey igo dsift}"
  read -r -a MODELS <<<"${MODELS-2d 25d}"
  read -r -a VARIANTS <<<"${VARIANTS-default shape-off box}"
  read -r -a VARIANTS25 <<<"${VARIANTS25-default anchors-off box}"
  TRAIN_EVERY=${TRAIN_EVERY:-1} TEST_EVERY=${TEST_EVERY:-1}
fi
variant_args() {
  case $1 in
    default) ;;
    shape-off) echo "--start-shape off" ;;
    anchors-off) echo "--anchors off" ;;
    slide-off) echo "--contour-slide off" ;;
    box) echo "--init detector" ;;
  esac
}
has_model() { [[ " ${MODELS[*]} " == *" $1 "* ]]; }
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
if has_model 25d; then
  # The 2.5D models' lab half: dlib's 68 points on the IMM images (its depth and metric scale).
  part_start imm68
  rm -rf "$OUT/imm68" "$OUT/imm68-dlib" && mkdir -p "$OUT/imm68"
  for f in "$DATA"/imm/*.jpg; do ln -s "$f" "$OUT/imm68/"; done
  run imm68_dlib.log "$BIN/aam25d-landmark" "$OUT/imm68" -o "$OUT/imm68-dlib"
  cp "$OUT"/imm68-dlib/imm68/*.pts "$OUT/imm68/"
  part_end imm68
fi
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
  # fit_variants MODEL ALGORITHM FEATURE VARIANT...: the held-out photographs' fits.
  fit_variants() {
    local m=$1 a=$2 f=$3 v fits
    shift 3
    for v in "$@"; do
      fits=$d/$a-$f-$v
      # shellcheck disable=SC2046
      run "${h}_${a}_${f}_$v.log" "$BIN/aam25d-fit" --model "$m" --algorithm "$a" \
        $(variant_args "$v") "$OUT/test_$h" -o "$fits"
      cp "$OUT/test_$h.txt" "$fits/images.txt"
      specs+=("$h:$a-$f:$v=$fits")
    done
  }
  for f in "${FEATURES[@]}"; do
    if has_model 2d; then
      m=$OUT/models/model2d_${h}_$f.aam25d
      run "build2d_${h}_$f.log" "$BIN/aam25d-build" --2d "$OUT/train_$h" --features "$f" -o "$m"
      fit_variants "$m" sic2d "$f" "${VARIANTS[@]}"
    fi
    if has_model 25d; then
      m=$OUT/models/model25_${h}_$f.aam25d
      run "build25_${h}_$f.log" "$BIN/aam25d-build" --multiview "$OUT/imm68" \
        --photos "$OUT/train_$h" --features "$f" -o "$m"
      fit_variants "$m" esfa "$f" "${VARIANTS25[@]}"
    fi
  done
  part_end "heldout_$h"
done

part_start report
asserts=()
if [[ $QUICK == 1 ]]; then
  # Measured on 25 AFW photographs against grey models of 168 (git 1a6e5fa+, docs/results/
  # exp9-wild.md): dlib 0.536; SIC 2D 0.252 from the default start, 0.253 from the mean shape;
  # the 2.5D model's ESFA 0.414 with its anchors (the default), 0.244 without. Asserted: dlib
  # above 0.45 (the scoring and the data are sound), SIC 2D above 0.15, the kept shape at most
  # 0.03 below the mean-shape start, and the 2.5D model's anchors worth at least 0.08.
  asserts=(--assert-auc dlib:-,0.45 --assert-auc sic2d-grey:default,0.15
    --assert-better sic2d-grey:default,sic2d-grey:shape-off,-0.03
    --assert-better esfa-grey:default,esfa-grey:anchors-off,0.08)
fi
"$PYTHON" "$ROOT/scripts/eval/exp9_wild.py" --gt "$WILD" --out "$OUT" "${asserts[@]}" "${specs[@]}"
part_end report
echo "results in $OUT (summary.md, exp9_wild.csv)" >&2
