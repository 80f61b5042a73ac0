#!/usr/bin/env bash
# Experiment 1 of the paper (section 6.1, figure 9): frequency and rate of convergence of the
# 2.5D algorithms (NFA, SFA, ENFA, ESFA) against the 2D AAM baselines (PO 2D, SIC 2D) and the
# combined 2D+3D AAM (PO 2D+3D, SIC 2D+3D: the 2D model built with --nrsfm), from
# starts perturbed off a ground truth by k times the models' standard deviations (eqs. 48-49).
#
#   scripts/eval/exp1_convergence.sh [--quick] [OUT_DIR]
#
# 1. Models: a 2.5D model (aam25d-build --multiview, views 1,3,4,5) and a 2D AAM (aam25d-build
#    --2d) of the same IMM persons 01-30 (quick: 01-05), unless MODEL25=FILE / MODEL2D=FILE are
#    given in the environment.
# 2. aam25d-eval-convergence on test images of those persons (the paper tests on frames of its
#    training individuals too): ground truth per image and model (annotation -> parameters ->
#    describe -> 100 iterations of ESFA / SIC), 2D RMS <= 1 px against it counts as converged.
#    Full: images 1 (frontal neutral) and 2 (frontal happy) of each person whose ground truth
#    stays within 4 px of the annotation (the 30-person models' refined fits sit at a median
#    3.1 px (2D) / 3.4 px (2.5D) from the integer-pixel IMM points, so 3 px would keep only a
#    third of them), k = 0.5..4 in steps of 0.5, 3 trials, 30 iterations at most (about
#    1.2 s of CPU per image, k and trial for the six algorithms: ~25 min on one core).
#    Quick: 5 persons' image 1 within 3 px, k in {0.5, 2}, 4 trials; asserts bounds.
# 3. scripts/eval/exp1_convergence.py: fig9a_frequency.png (share converged vs k),
#    fig9b_rate.png (mean RMS vs iteration of the converged trials, averaged over k > 0, and at
#    k = 2), fig9c_start_rms.png (share converged vs the start RMS in px), summary.md (tables),
#    iterations_to_converge.csv (for experiment 5's cost table).
#
# Environment: BIN (tools: aam25d-build, aam25d-eval-convergence; default build/bin), AAM25D_DATA,
# MODEL25, MODEL2D, ALGORITHMS (comma separated, default all eight and the 2D ones),
# THREADS (driver threads; default 1), TRIALS (full run: trials per image and
# k, default 3), PYTHON (a python3 with matplotlib).
# Outputs in OUT_DIR (default ${TMPDIR:-/tmp}/aam25d-exp1-convergence[-quick]): fits.csv,
# iterations.csv, gt.csv, the PNGs, summary.md, iterations_to_converge.csv, commands.txt,
# timings.tsv, machine.txt, logs/.
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
eval_init exp1-convergence "$@"

require_tools aam25d-build aam25d-eval-convergence
require_data imm

if [[ $QUICK == 1 ]]; then
  PERSONS=($(persons 1 5))
  VIEWS=(1)
  K=0.5,2
  TRIALS=4
  GT_MAX_RMS=3
else
  PERSONS=($(persons 1 30))
  VIEWS=(1 2)
  K=0.5,1,1.5,2,2.5,3,3.5,4
  TRIALS=${TRIALS:-3}
  GT_MAX_RMS=4
fi
THREADS=${THREADS:-1}

# ------------------------------------------------------------------------------------------
part_start models
if [[ -z ${MODEL25:-} || -z ${MODEL2D:-} ]]; then
  rm -rf "$OUT/train" && link_persons "$OUT/train" "${PERSONS[@]}"
fi
if [[ -z ${MODEL25:-} ]]; then
  MODEL25=$OUT/model25.aam25d
  run build25.log "$BIN/aam25d-build" --multiview "$OUT/train" --views 1,3,4,5 -o "$MODEL25"
fi
if [[ -z ${MODEL2D:-} ]]; then
  MODEL2D=$OUT/model2d.aam25d
  run build2d.log "$BIN/aam25d-build" --2d "$OUT/train" --nrsfm -o "$MODEL2D"
fi
part_end models

# ------------------------------------------------------------------------------------------
part_start fits
rm -rf "$OUT/test" && mkdir -p "$OUT/test"
for p in "${PERSONS[@]}"; do
  for v in "${VIEWS[@]}"; do
    for f in "$DATA/imm/$p-$v"?.jpg "$DATA/imm/$p-$v"?.dat; do ln -sf "$f" "$OUT/test/"; done
  done
done
run convergence.log "$BIN/aam25d-eval-convergence" --model "$MODEL25" --model "$MODEL2D" \
  --algorithms "${ALGORITHMS:-po2d,sic2d,po2d3d,sic2d3d,nfa,sfa,enfa,esfa}" --k "$K" --trials "$TRIALS" --max-iterations 30 \
  --seed 1 --threads "$THREADS" --gt-max-rms "$GT_MAX_RMS" "$OUT/test" -o "$OUT/fits.csv" \
  --iterations-csv "$OUT/iterations.csv" --gt-csv "$OUT/gt.csv"
part_end fits

# ------------------------------------------------------------------------------------------
part_start plots
asserts=()
if [[ $QUICK == 1 ]]; then
  # Bounds the quick set supports with a margin (measured: docs/results/exp1-convergence.md).
  # The lead over PO 2D was 20 points: ESFA 100 against 60 % on 5 images before the 2.5D model
  # had expression shapes, 93.8 against 75 % on the 4 images within 3 px since (2026-12-22).
  asserts=(--assert-at-least esfa,0.5,0.9 --assert-at-least esfa,2,0.85
    --assert-better esfa,po2d,2,0.15)
fi
"$PYTHON" "$ROOT/scripts/eval/exp1_convergence.py" --fits "$OUT/fits.csv" \
  --iterations "$OUT/iterations.csv" --log "$OUT/logs/convergence.log" --out "$OUT" \
  --title "$([[ $QUICK == 1 ]] && echo 'quick: ')IMM persons ${PERSONS[0]}-${PERSONS[-1]}, images ${VIEWS[*]}, $TRIALS trials" \
  "${asserts[@]}"
part_end plots
echo "results in $OUT (summary.md)" >&2
