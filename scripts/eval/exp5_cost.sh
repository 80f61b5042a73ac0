#!/usr/bin/env bash
# Experiment 5 (paper section 6.6, table 2): computational cost of every algorithm.
#
#   scripts/eval/exp5_cost.sh [--quick] [OUT_DIR]
#
# Runs aam25d-bench-fit (ms per iteration of the eight 2.5D algorithms and of PO 2D / SIC 2D on
# synthetic models of the paper's size: n = 12, m = 79, a 69K-pixel base mesh, and a 20K one;
# single-threaded, 10 iterations x 7 repetitions, medians; ratios to SFA from the same run)
# and puts the numbers beside the paper's MATLAB table. Iterations to converge come from
# experiment 1 when EXP1_DIR names its output folder (iterations_to_converge.csv); the time to
# converge is then ms per iteration x mean iterations.
# --quick: the 20K mesh only, 3 repetitions (CI: checks the table is complete and that PO 2D is
# the cheapest algorithm per iteration, as the paper's table has it).
# Outputs: OUT/cost.csv, OUT/summary.md, OUT/exp5_cost.png. Environment: BIN (tools), PYTHON.
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
eval_init exp5-cost "$@"

part_start bench
# No speed bound here (the benchmark's own CI check): a loaded machine must not stop the table.
bench=("$BIN/aam25d-bench-fit" --threads 1 --bound-ms 0 --csv "$OUT/cost.csv")
if [[ $QUICK == 1 ]]; then bench+=(--quick); else bench+=(--sizes 69000,20000); fi
run bench.log "${bench[@]}"
part_end bench

iters=()
if [[ -n ${EXP1_DIR:-} && -f $EXP1_DIR/iterations_to_converge.csv ]]; then
  iters=(--iterations "$EXP1_DIR/iterations_to_converge.csv")
fi
check=()
[[ $QUICK == 0 ]] || check=(--check)
"$PYTHON" "$ROOT/scripts/eval/exp5_cost.py" --csv "$OUT/cost.csv" --machine "$OUT/machine.txt" \
  --bench-log "$OUT/logs/bench.log" --png "$OUT/exp5_cost.png" "${iters[@]}" "${check[@]}" \
  >"$OUT/summary.md"
echo "done: $OUT/summary.md" >&2
