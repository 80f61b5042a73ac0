# Experiment 3 (paper section 6.3, figure 11): the quick run of scripts/eval/exp3_robustness.sh
# builds a 5-person IMM model, sweeps ERSFA and ESFA (the script's --quick set) over +-30 deg in
# 5-degree steps and asserts the bounds documented in docs/results/exp3-robustness.md; the
# robust algorithms' own tests are in tests/fitter/fitter_robust_test.cpp.
# aam25d-eval-robustness is part of `all`.
add_test(NAME eval_exp3_robustness_quick
         COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/eval/exp3_robustness.sh --quick
                 ${PROJECT_BINARY_DIR}/eval-quick/exp3)
set_tests_properties(eval_exp3_robustness_quick PROPERTIES
                     ENVIRONMENT BIN=${PROJECT_BINARY_DIR}/bin LABELS eval TIMEOUT 600)
