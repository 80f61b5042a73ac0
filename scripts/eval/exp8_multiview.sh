#!/usr/bin/env bash
# Experiment 8 (beyond the paper): one model fitted to a calibrated rig's views at once
# (aam25d-fit --calib RIG --views ...), against the single view of experiment 4.
#
#   scripts/eval/exp8_multiview.sh [--quick] [OUT_DIR]
#
# 1. Synthetic 3-camera captures (aam25d-synth, exact rig and 3D truth): a --stereo model of the
#    first faces; the others fitted with cameras 1+2+3, 1+3 and 1 alone; eq. 50 over all 68
#    points against the generator's 3D landmarks.
# 2. UTwente 3-camera captures (calibration2, 10 mm squares, dlib landmarks), leave-one-frame-out
# folds as in experiment 4 (fold k: the k-th frame of every subject out of the model). Each
# held-out frame is fitted with the tools' defaults (automatic start) three ways: left + middle
# + right (the 3-camera rig), left + right (cameras 1 and 3 of the same rig: --views L - R) and
# left alone (the one-view fit). The 3D shape in camera 1's (left) frame is compared
# with the stereo triangulation of the same frame's dlib landmarks over the inner 51 points
# (eq. 50: absolute, and with the centroid removed), plus the 2D RMS against dlib's points in the
# left image. Outputs in OUT_DIR (default ${TMPDIR:-/tmp}/aam25d-exp8-multiview[-quick]):
# multiview.csv (one row per fit), summary.md, exp8-multiview.png, commands.txt, timings.tsv,
# machine.txt, logs/.
# --quick: 12 synthetic faces (8 in the model), one UTwente fold, ESFA; asserts bounds (QUICK_BOUNDS below) and exits 1 when one is violated.
# Environment: BIN (default build/bin: aam25d-synth, -build, -fit, -landmark, -calib), AAM25D_DATA
# (default ../shared/data).
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
source "$(dirname "${BASH_SOURCE[0]}")/synthetic.sh"
source "$(dirname "${BASH_SOURCE[0]}")/utwente.sh"
eval_init exp8-multiview "$@"
PY=("$PYTHON" "$ROOT/scripts/eval/exp8_multiview.py")
require_tools aam25d-synth aam25d-build aam25d-fit aam25d-landmark aam25d-calib
require_data utwente-3cam

if [[ $QUICK == 1 ]]; then
  ALGOS=(esfa)
  UT_FOLDS=(4)
  SYN_FACES=12 SYN_TRAIN=8
  # Means over the quick run's rig fits, about twice what was measured (docs/results.md,
  # experiment 8).
  QUICK_BOUNDS=(--max-rig-abs 8 --max-rig-rms2d 20 --max-synthetic-rig-abs 6)
else
  ALGOS=(esfa sfa ersfa)
  UT_FOLDS=(0 1 2 3 4)
  SYN_FACES=60 SYN_TRAIN=40
  QUICK_BOUNDS=()
fi

# ------------------------------------------------------------------------------------------
# 1. Synthetic 3-camera captures with exact 3D truth (aam25d-synth): a --stereo model of the
#    first faces (the exact rig), the remaining faces fitted with cameras 1+2+3, 1+3 and 1 alone.
part_start synthetic
S=$OUT/synthetic
syn_prepare "$S" "$SYN_FACES" "$SYN_TRAIN"
for a in "${ALGOS[@]}"; do
  run "syn_${a}_3views.log" "$BIN/aam25d-fit" --model "$S/model.aam25d" --algorithm "$a" \
    --calib "$S/captures/rig_truth.yml" --views "$S/test/cam1" "$S/test/cam2" "$S/test/cam3" \
    -o "$S/fit_${a}_3views"
  run "syn_${a}_2views.log" "$BIN/aam25d-fit" --model "$S/model.aam25d" --algorithm "$a" \
    --calib "$S/captures/rig_truth.yml" --views "$S/test/cam1" - "$S/test/cam3" \
    -o "$S/fit_${a}_2views"
  run "syn_${a}_1view.log" "$BIN/aam25d-fit" --model "$S/model.aam25d" --algorithm "$a" \
    "$S/test/cam1" -o "$S/fit_${a}_1view"
done
run syn_collect.log "${PY[@]}" collect-synthetic --truth "$S/captures/truth.json" \
  --out "$S/rows.csv" "$S"
part_end synthetic

# ------------------------------------------------------------------------------------------
# 2. UTwente 3-camera captures, held-out frames
part_start prepare
U=$OUT/utwente
rm -rf "$U" && mkdir -p "$U"
ut_prepare "$U"
part_end prepare

folds=()
for k in "${UT_FOLDS[@]}"; do
  part_start "fold$k"
  F=$U/fold$k
  ut_fold "$U" "$k"
  for a in "${ALGOS[@]}"; do
    for s in "${UT_SUBJECTS[@]}"; do
      # One rig run per subject: the subjects' held-out frames share frame numbers.
      V=$F/views/$s
      run "fold${k}_${a}_${s}_3views.log" "$BIN/aam25d-fit" --model "$F/model.aam25d" \
        --algorithm "$a" --calib "$U/rig.yml" --views "$V/left" "$V/middle" "$V/right" \
        -o "$F/fit_${a}_3views"
      run "fold${k}_${a}_${s}_2views.log" "$BIN/aam25d-fit" --model "$F/model.aam25d" \
        --algorithm "$a" --calib "$U/rig.yml" --views "$V/left" - "$V/right" \
        -o "$F/fit_${a}_2views"
      run "fold${k}_${a}_${s}_1view.log" "$BIN/aam25d-fit" --model "$F/model.aam25d" \
        --algorithm "$a" "$V/left" -o "$F/fit_${a}_1view"
    done
  done
  folds+=("$F")
  part_end "fold$k"
done

part_start report
run collect.log "${PY[@]}" collect --rig "$U/rig.yml" --lm "$U/lm" --out "$U/rows.csv" \
  "${folds[@]}"
rc=0
"${PY[@]}" report --out "$OUT" --quick "$QUICK" --machine "$OUT/machine.txt" \
  --timings "$OUT/timings.tsv" --calib-log "$OUT/logs/ut_calib.log" "${QUICK_BOUNDS[@]}" \
  "$S/rows.csv" "$U/rows.csv" \
  >"$OUT/logs/report.log" || rc=$?
part_end report
echo "done: $OUT/summary.md ($SECONDS s)" >&2
exit $rc
