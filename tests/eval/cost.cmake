# Experiment 5 (computational cost): the quick benchmark and its table, in CI.
add_test(NAME eval_exp5_cost_quick
  COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/eval/exp5_cost.sh --quick ${PROJECT_BINARY_DIR}/eval-quick/exp5)
set_tests_properties(eval_exp5_cost_quick PROPERTIES
  ENVIRONMENT BIN=${PROJECT_BINARY_DIR}/bin LABELS eval TIMEOUT 600)
