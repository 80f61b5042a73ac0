#!/usr/bin/env bash
# Experiment 7 (issue 14): fitting faces the model has never seen, with the MAP priors
# (fitter/internal/parameter_prior.h) and the coarse-to-fine levels. Leave-persons-out on IMM persons
# 01-30: 5 folds of 6 persons, a 2.5D model (aam25d-build --multiview, default options: the prior
# weight chosen inside the 24 training persons, two coarse levels) and a 2D AAM (aam25d-build
# --2d) of the other 24, fitting the fold's 36 images with aam25d-fit's defaults (the default
# start, all levels, 40 iterations per level) with ESFA, SFA, SIC 2D and PO 2D at the model's
# default prior, no prior (--prior 0) and two other weights; ESFA and SIC 2D also with the finest
# level alone (--levels finest), ESFA from the Viola-Jones start (--init detector --detector
# haar) with and without the levels, from dlib's HOG detector box (--detector dlib: variant
# hog), ESFA with dlib's points kept as soft constraints (--anchors 0.03) and ESFA with one
# noise variance for every sample (--pixel-noise uniform, the paper's: variant uniform). Feature
# appearance (issue 15): per fold and feature type (igo, dsift) a 2.5D and a 2D model built with
# --features, fitted by ESFA, SFA, SIC 2D and PO 2D at the default prior, ESFA also at --prior 0
# and with the finest level alone (variant features-TYPE[-finest]). Baselines on the
# same images: dlib's 68-point predictor (aam25d-landmark;
# trained on other data, it never saw IMM) and OpenCV's FacemarkAAM trained on the fold's 24
# persons (aam25d-eval-opencv-aam). Every row is also scored on the 10 points IMM shares with
# iBUG-68 (aam25d-inspect --json: ibug68_shared). Seen persons: a model of 01-30 fitting its
# own 180 images, ESFA at the default and at --prior 0, with grey and with each feature type.
#
#   scripts/eval/exp7_unseen.sh [--quick] [OUT_DIR]
#
# --quick: persons 01-12 in 2 folds, ESFA and SIC 2D at the default and 0, no variants,
# baselines or seen set; asserts the bounds measured for it (see the assert line below).
# Environment: BIN, AAM25D_DATA, JOBS (fit processes at a time, default 1), PYTHON. Full runs
# take subsets (space separated; empty for none): ALGOS, PRIORS, VARIANTS (ALGORITHM:VARIANT,
# anchors-SD for --anchors SD, slide-off for --contour-slide off), FEATURES, BANDS
# (aam25d-build --band F per fold, 0 for none where the default models have 0.05: ESFA and SIC
# 2D at the default prior, variant band-F, and ESFA with --pixel-noise uniform, variant
# band-F-uniform); SEEN=0 and BASELINES=0 leave those parts out.
# Outputs in OUT_DIR (default ${TMPDIR:-/tmp}/aam25d-exp7-unseen[-quick]): exp7_unseen.csv
# (set,fold,algorithm,prior,variant,image,rms_px,rms10_px,status,seconds), exp7-ced-unseen.png,
# exp7-ced-seen.png, exp7-ced-features-unseen.png and -seen.png (per feature type), summary.md
# (with the share per IMM image kind and feature type), models/, fits/, logs/, commands.txt,
# timings.tsv, machine.txt.
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
eval_init exp7-unseen "$@"

require_tools aam25d-build aam25d-fit aam25d-inspect
require_data imm
JOBS=${JOBS:-1}
if [[ $QUICK == 1 ]]; then
  LAST=12 FOLDS=2 ALGOS=(esfa sic2d) PRIORS=(default 0) SEEN=0 VARIANTS=() BASELINES=0
  FEATURES=() BANDS=()
else
  LAST=30 FOLDS=5
  read -r -a ALGOS <<<"${ALGOS-esfa sfa sic2d po2d}"
  read -r -a PRIORS <<<"${PRIORS-default 0 300 3000}"
  SEEN=${SEEN:-1} BASELINES=${BASELINES:-1}
  # ALGORITHM:VARIANT at the default prior; variants name aam25d-fit options (variant_args).
  read -r -a VARIANTS <<<"${VARIANTS-esfa:finest esfa:haar esfa:haar-finest esfa:hog esfa:anchors esfa:uniform sic2d:finest}"
  # FEATURE_FITS: ALGORITHM:PRIOR:LEVELS per feature type.
  read -r -a FEATURES <<<"${FEATURES-igo dsift}"
  read -r -a BANDS <<<"${BANDS-0}"
  FEATURE_FITS=(esfa:default:all esfa:0:all esfa:default:finest sfa:default:all
    sic2d:default:all po2d:default:all)
  require_tools aam25d-landmark aam25d-eval-opencv-aam
fi
PER_FOLD=$((LAST / FOLDS))
prior_args() { [[ $1 == default ]] || echo "--prior $1"; }
variant_args() {
  case $1 in
    default) ;;
    finest) echo "--levels finest" ;;
    haar) echo "--init detector --detector haar" ;;
    features-*-finest) echo "--levels finest" ;;
    features-*) ;;
    uniform | band-*-uniform) echo "--pixel-noise uniform" ;;
    band-*) ;;
    haar-finest) echo "--init detector --detector haar --levels finest" ;;
    hog) echo "--init detector --detector dlib" ;;
    anchors) echo "--anchors 0.03" ;;
    slide-off) echo "--contour-slide off" ;;
    anchors-*) echo "--anchors ${1#anchors-}" ;;
  esac
}
echo "folds $FOLDS of $PER_FOLD persons (01-$LAST), algorithms ${ALGOS[*]}, priors ${PRIORS[*]}" \
  >>"$OUT/machine.txt"
mkdir -p "$OUT/models" "$OUT/fits"

# fit_one DIR MODEL ALG PRIOR TEST_DIR [VARIANT]; DIR.ok marks a finished folder.
fit_one() {
  local dir=$1
  rm -rf "$dir" "$dir.ok"
  # shellcheck disable=SC2046
  run "$(basename "$(dirname "$dir")")_$(basename "$dir").log" "$BIN/aam25d-fit" --model "$2" \
    --algorithm "$3" $(prior_args "$4") $(variant_args "${6:-default}") "$5" -o "$dir"
  touch "$dir.ok"
}
# baselines_one K: dlib's points and FacemarkAAM's fits of fold K's unseen persons (.pts).
baselines_one() {
  local k=$1 d=$OUT/fits/fold$1
  rm -rf "$d/dlib" "$d/dlib.ok" "$d/opencv-aam" "$d/opencv-aam.ok"
  run "fold${k}_dlib.log" "$BIN/aam25d-landmark" "$OUT/test_$k" -o "$d/dlib-out"
  mv "$d/dlib-out/test_$k" "$d/dlib" && rm -rf "$d/dlib-out" && touch "$d/dlib.ok"
  run "fold${k}_opencv_train.log" "$BIN/aam25d-eval-opencv-aam" train \
    --out "$OUT/models/opencv_aam_$k.yaml" "$OUT/train_$k"
  run "fold${k}_opencv_fit.log" "$BIN/aam25d-eval-opencv-aam" fit \
    --model "$OUT/models/opencv_aam_$k.yaml" --csv "$d/opencv-aam.csv" --test-set unseen \
    --points-out "$d/opencv-aam" "$OUT/test_$k"
  touch "$d/opencv-aam.ok"
}
wait_slot() { while [[ $(jobs -rp | wc -l) -ge $JOBS ]]; do wait -n || true; done; }
# queue_variant MODEL ALG PRIOR VARIANT: fold k's fit of that variant, in the background when a
# slot is free, and its spec for the report.
queue_variant() {
  wait_slot
  fit_one "$OUT/fits/fold$k/$2-$3-$4" "$1" "$2" "$3" "$OUT/test_$k" "$4" &
  specs+=("unseen:$k:$2:$3:$4=$OUT/fits/fold$k/$2-$3-$4")
}

specs=()
for ((k = 0; k < FOLDS; k++)); do
  part_start "fold_$k"
  test_persons=() train_persons=()
  for p in $(persons 1 "$LAST"); do
    if (( (10#$p - 1) / PER_FOLD == k )); then test_persons+=("$p"); else train_persons+=("$p"); fi
  done
  rm -rf "$OUT/train_$k" "$OUT/test_$k"
  link_persons "$OUT/train_$k" "${train_persons[@]}"
  link_persons "$OUT/test_$k" "${test_persons[@]}"
  m25=$OUT/models/model25_$k.aam25d m2d=$OUT/models/model2d_$k.aam25d
  run "build25_$k.log" "$BIN/aam25d-build" --multiview "$OUT/train_$k" -o "$m25"
  run "build2d_$k.log" "$BIN/aam25d-build" --2d "$OUT/train_$k" -o "$m2d"
  for a in "${ALGOS[@]}"; do
    model=$m25
    is_2d_algorithm "$a" && model=$m2d
    for w in "${PRIORS[@]}"; do
      wait_slot
      fit_one "$OUT/fits/fold$k/$a-$w" "$model" "$a" "$w" "$OUT/test_$k" &
      specs+=("unseen:$k:$a:$w=$OUT/fits/fold$k/$a-$w")
    done
  done
  for v in "${VARIANTS[@]}"; do
    a=${v%%:*} variant=${v#*:} model=$m25
    is_2d_algorithm "$a" && model=$m2d
    queue_variant "$model" "$a" default "$variant"
  done
  for f in "${FEATURES[@]}"; do
    m25f=$OUT/models/model25_${k}_$f.aam25d m2df=$OUT/models/model2d_${k}_$f.aam25d
    run "build25_${k}_$f.log" "$BIN/aam25d-build" --multiview "$OUT/train_$k" --features "$f" \
      -o "$m25f"
    run "build2d_${k}_$f.log" "$BIN/aam25d-build" --2d "$OUT/train_$k" --features "$f" -o "$m2df"
    for ff in "${FEATURE_FITS[@]}"; do
      IFS=: read -r a w levels <<<"$ff"
      variant=features-$f
      [[ $levels == finest ]] && variant+=-finest
      model=$m25f
      is_2d_algorithm "$a" && model=$m2df
      queue_variant "$model" "$a" "$w" "$variant"
    done
  done
  for b in "${BANDS[@]}"; do
    m25b=$OUT/models/model25_${k}_band$b.aam25d m2db=$OUT/models/model2d_${k}_band$b.aam25d
    run "build25_${k}_band$b.log" "$BIN/aam25d-build" --multiview "$OUT/train_$k" --band "$b" \
      -o "$m25b"
    run "build2d_${k}_band$b.log" "$BIN/aam25d-build" --2d "$OUT/train_$k" --band "$b" -o "$m2db"
    for a in esfa sic2d; do
      model=$m25b
      is_2d_algorithm "$a" && model=$m2db
      queue_variant "$model" "$a" default "band-$b"
    done
    # One noise variance (2D AAMs hold no residual scales and always fit so: ESFA alone).
    queue_variant "$m25b" esfa default "band-$b-uniform"
  done
  if [[ $BASELINES == 1 ]]; then
    wait_slot
    baselines_one "$k" &
    specs+=("unseen:$k:dlib:-=$OUT/fits/fold$k/dlib"
      "unseen:$k:opencv-aam:-=$OUT/fits/fold$k/opencv-aam")
  fi
  wait
  part_end "fold_$k"
done
if [[ $SEEN == 1 ]]; then
  part_start seen
  rm -rf "$OUT/train_all"
  mapfile -t all < <(persons 1 30)
  link_persons "$OUT/train_all" "${all[@]}"
  run build25_all.log "$BIN/aam25d-build" --multiview "$OUT/train_all" -o "$OUT/models/model25_all.aam25d"
  for w in default 0; do
    wait_slot
    fit_one "$OUT/fits/seen/esfa-$w" "$OUT/models/model25_all.aam25d" esfa "$w" "$OUT/train_all" &
    specs+=("seen:all:esfa:$w=$OUT/fits/seen/esfa-$w")
  done
  for f in "${FEATURES[@]}"; do
    m=$OUT/models/model25_all_$f.aam25d
    run "build25_all_$f.log" "$BIN/aam25d-build" --multiview "$OUT/train_all" --features "$f" -o "$m"
    for w in default 0; do
      wait_slot
      fit_one "$OUT/fits/seen/esfa-$w-features-$f" "$m" esfa "$w" "$OUT/train_all" \
        "features-$f" &
      specs+=("seen:all:esfa:$w:features-$f=$OUT/fits/seen/esfa-$w-features-$f")
    done
  done
  wait
  part_end seen
fi
for s in "${specs[@]}"; do
  [[ -f ${s#*=}.ok ]] || { echo "FAILED: ${s#*=} (see $OUT/logs)" >&2; exit 1; }
done

part_start report
asserts=()
if [[ $QUICK == 1 ]]; then
  # With 6 training persons per model (measured on 2d4d6bd+, 72 unseen images): SIC 2D 34.7 %
  # at the fallback weight against 20.8 % without the prior; ESFA 45.8 % either way (median
  # 7.73 px against 8.13). With the coarse-to-fine levels (ff30254+): SIC 2D 43.1 against
  # 30.6 %, ESFA 48.6 against 45.8 %. Asserted: SIC 2D gains at least 7 points, ESFA loses at
  # most 3.
  asserts=(--assert-better sic2d:default,sic2d:0,unseen,0.07
    --assert-better esfa:default,esfa:0,unseen,-0.03)
fi
"$BIN/aam25d-inspect" --json "$OUT/models/model25_0.aam25d" >"$OUT/model25_0.json"
"$PYTHON" "$ROOT/scripts/eval/exp7_unseen.py" --gt "$DATA/imm" --out "$OUT" \
  --models "$OUT/models" --shared "$OUT/model25_0.json" "${asserts[@]}" "${specs[@]}"
part_end report
echo "results in $OUT (summary.md, exp7_unseen.csv)" >&2
