#!/usr/bin/env bash
# Experiment 4: 3D shape recovery from one view (the paper's section 6.4 and table 1, eq. 50).
#
#   scripts/eval/exp4_shape3d.sh [--quick] [OUT_DIR]
#
# 1. Synthetic, exact 3D truth: aam25d-synth renders 3-camera captures of random faces drawn
#    from a known shape model (truth.json holds every face's 68 landmarks in the camera-1 frame,
#    in mm, straight from the generator). A --stereo model is built from the first faces
#    (against the exact rig, rig_truth.yml); the camera-1 images of the remaining faces (not in
#    the model) are fitted; eq. 50 against the generator's 3D landmarks, all 68 points.
# 2. UTwente 3-camera captures (calibration2, 10 mm squares, dlib landmarks): fold k leaves the
#    k-th frame of every subject out of the model; the held-out frames' camera-1 (left) images
#    are fitted and compared with the stereo triangulation of the same frame's dlib points
#    (inner 51 points: the jaw line is a silhouette that does not triangulate), plus the 2D
#    RMS against dlib's points in the fitted image.
# Both: every algorithm in ALGOS, from the detector and from the landmarks (PnP on the .pts
# beside each image); eq. 50 absolute and with the centroid removed ("centred").
# Outputs in OUT_DIR (default ${TMPDIR:-/tmp}/aam25d-exp4-shape3d[-quick]): shape3d.csv (one
# row per fit), summary.md, exp4-*.png, commands.txt, timings.tsv, machine.txt, logs/.
# --quick: 12 synthetic faces (8 in the model, 4 fitted), one UTwente fold, ESFA and ERSFA;
#    asserts bounds (see QUICK_BOUNDS below) and exits 1 when one is violated.
# Environment: BIN (default build/bin: aam25d-synth, -build, -fit, -landmark, -calib),
# AAM25D_DATA (default ../shared/data), MAX_ITERATIONS (aam25d-fit --max-iterations).
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
source "$(dirname "${BASH_SOURCE[0]}")/synthetic.sh"
source "$(dirname "${BASH_SOURCE[0]}")/utwente.sh"
eval_init exp4-shape3d "$@"
PY=("$PYTHON" "$ROOT/scripts/eval/exp4_shape3d.py")
FIT_OPTS=()
[[ -z ${MAX_ITERATIONS:-} ]] || FIT_OPTS=(--max-iterations "$MAX_ITERATIONS")
require_tools aam25d-synth aam25d-build aam25d-fit aam25d-landmark aam25d-calib
require_data utwente-3cam

if [[ $QUICK == 1 ]]; then
  ALGOS=(esfa ersfa)
  UT_FOLDS=(4)
  SYN_FACES=12 SYN_TRAIN=8
  # Bounds asserted in quick mode: means over the ESFA and ERSFA fits (synthetic from the
  # landmarks, UTwente from the detector), about twice what was measured: synthetic centred
  # 3.8 mm, absolute 29 mm; UTwente centred 3.6 mm, 2D 9.0 px (docs/results/exp4-shape3d.md).
  QUICK_BOUNDS=(--max-synthetic-centred 8 --max-synthetic-abs 60 --max-utwente-centred 10
    --max-utwente-rms2d 20)
else
  ALGOS=(esfa sfa enfa nfa ersfa rsfa ernfa rnfa)
  UT_FOLDS=(0 1 2 3 4)
  SYN_FACES=60 SYN_TRAIN=40
  QUICK_BOUNDS=()
fi
INITS=(detector landmarks)

# ------------------------------------------------------------------------------------------
# 1. Synthetic faces with exact 3D truth
part_start synthetic
S=$OUT/synthetic
syn_prepare "$S" "$SYN_FACES" "$SYN_TRAIN"
for a in "${ALGOS[@]}"; do
  for init in "${INITS[@]}"; do
    run "syn_fit_${a}_$init.log" "$BIN/aam25d-fit" "${FIT_OPTS[@]}" --model "$S/model.aam25d" \
      --algorithm "$a" --init "$init" "$S/test/cam1" -o "$S/fit_${a}_$init"
  done
done
run syn_collect.log "${PY[@]}" collect-synthetic --truth "$S/captures/truth.json" \
  --out "$S/rows.csv" "$S"
part_end synthetic

# ------------------------------------------------------------------------------------------
# 2. UTwente 3-camera captures, held-out frames
part_start utwente
U=$OUT/utwente
rm -rf "$U" && mkdir -p "$U"
ut_prepare "$U"
folds=()
for k in "${UT_FOLDS[@]}"; do
  F=$U/fold$k
  ut_fold "$U" "$k"
  for a in "${ALGOS[@]}"; do
    for init in "${INITS[@]}"; do
      run "ut_fold${k}_fit_${a}_$init.log" "$BIN/aam25d-fit" "${FIT_OPTS[@]}" \
        --model "$F/model.aam25d" --algorithm "$a" --init "$init" "$F/test" -o "$F/fit_${a}_$init"
    done
  done
  folds+=("$F")
done
run ut_collect.log "${PY[@]}" collect-utwente --rig "$U/rig.yml" --lm "$U/lm" \
  --out "$U/rows.csv" "${folds[@]}"
part_end utwente

# ------------------------------------------------------------------------------------------
part_start report
{
  echo "synthetic model ($SYN_TRAIN of $SYN_FACES faces): $(grep -E '^shape model|^appearance' "$OUT/logs/syn_build.log" | tr '\n' ' ')"
  echo "UTwente calibration: $(grep -E '^overall RMS' "$OUT/logs/ut_calib.log")"
  for k in "${UT_FOLDS[@]}"; do
    echo "UTwente fold $k model: $(grep -E '^shape model|^appearance' "$OUT/logs/ut_fold${k}_build.log" | tr '\n' ' ')"
  done
} >"$OUT/models.txt"
rc=0
"${PY[@]}" report --out "$OUT" --quick "$QUICK" --models "$OUT/models.txt" \
  --machine "$OUT/machine.txt" --timings "$OUT/timings.tsv" "${QUICK_BOUNDS[@]}" \
  "$S/rows.csv" "$U/rows.csv" >"$OUT/logs/report.log" || rc=$?
part_end report
echo "done: $OUT/summary.md ($SECONDS s)" >&2
exit $rc
