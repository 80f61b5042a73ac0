#!/usr/bin/env bash
# Experiment 3 of the paper (section 6.3, figure 11): robustness of the fitters to head rotation
# and occlusion. A real near-frontal image (IMM 01-1m) is fitted with ESFA; the fitted instance
# is rendered turned about the head centre in roll, pitch and yaw (0 -> +-MAX deg), each half
# tracked frame by frame from the frontal frame, plain and with a striped block over a quarter of
# the face.
#
#   scripts/eval/exp3_robustness.sh [--quick] [OUT_DIR]
#
# 1. Model: aam25d-build --multiview of IMM persons 01-30 (quick: 01-05), views 1,3,4,5, unless
#    MODEL=FILE is given in the environment.
# 2. aam25d-eval-robustness: full: all 8 algorithms, +-90 deg in STEP-degree steps (default 1),
#    3 axes, with and without the occluder. Quick: ersfa and esfa over +-30 deg in 5-degree steps
#    (about a minute on the 2-core machine, model included), and asserts the bounds below.
# 3. scripts/eval/exp3_robustness.py: exp3_robustness.png (RMS vs angle, one panel per axis),
#    exp3_robustness_occluded.png, exp3_rotation_error.png, exp3_frames.png (renders with the
#    first algorithm's fit), summary.md.
#
# Environment: BIN (tools: aam25d-build, aam25d-eval-robustness; default build/bin), AAM25D_DATA,
# MODEL, IMAGE (default IMM 01-1m.jpg), STEP, MAX_ITERATIONS (per tracked frame; default 40),
# THREADS (sequences in parallel; default 1),
# PYTHON (a python3 with matplotlib).
# Outputs in OUT_DIR (default ${TMPDIR:-/tmp}/aam25d-exp3-robustness[-quick]):
# exp3_robustness.csv, the PNGs, summary.md, frames/, commands.txt, timings.tsv, machine.txt, logs/.
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
eval_init exp3-robustness "$@"

require_tools aam25d-build aam25d-eval-robustness
require_data imm
IMAGE=${IMAGE:-$DATA/imm/01-1m.jpg}
THREADS=${THREADS:-1}
MAX_ITERATIONS=${MAX_ITERATIONS:-40}

# shellcheck disable=SC2207  # word splitting of seq output is intended
if [[ $QUICK == 1 ]]; then
  PERSONS=($(persons 1 5))
  ALGORITHMS=ersfa,esfa
  MAX_ANGLE=30
  STEP=${STEP:-5}
else
  PERSONS=($(persons 1 30))
  ALGORITHMS=rsfa,rnfa,ersfa,ernfa,sfa,nfa,esfa,enfa
  MAX_ANGLE=90
  STEP=${STEP:-1}
fi

# ------------------------------------------------------------------------------------------
part_start model
if [[ -z ${MODEL:-} ]]; then
  rm -rf "$OUT/train" && link_persons "$OUT/train" "${PERSONS[@]}"
  MODEL=$OUT/model.aam25d
  run build.log "$BIN/aam25d-build" --multiview "$OUT/train" --views 1,3,4,5 -o "$MODEL"
fi
part_end model

# ------------------------------------------------------------------------------------------
part_start sweeps
rm -rf "$OUT/frames"
run robustness.log "$BIN/aam25d-eval-robustness" --model "$MODEL" --image "$IMAGE" \
  --algorithms "$ALGORITHMS" --axes roll,pitch,yaw --occlusion none,block \
  --max-angle "$MAX_ANGLE" --step "$STEP" --max-iterations "$MAX_ITERATIONS" \
  --threads "$THREADS" --frames "$OUT/frames" -o "$OUT/exp3_robustness.csv"
part_end sweeps

# ------------------------------------------------------------------------------------------
part_start plots
checks=()
# shellcheck disable=SC2207  # word splitting of seq output is intended
if [[ $QUICK == 1 ]]; then
  # Bounds the quick set supports with a margin (measured values: docs/results/exp3-robustness.md).
  checks=(--check "max_rms ersfa all none 30 2.0"
          --check "max_rms ersfa all block 30 2.0"
          --check "better_mean ersfa esfa block 30")
fi
run summary.log "$PYTHON" "$ROOT/scripts/eval/exp3_robustness.py" "$OUT/exp3_robustness.csv" \
  --frames "$OUT/frames" --out "$OUT" --machine "$OUT/machine.txt" "${checks[@]}"
part_end plots
cat "$OUT/summary.md"
