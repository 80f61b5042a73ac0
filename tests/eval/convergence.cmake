# Experiment 1 (section 6.1, figure 9): the quick run of scripts/eval/exp1_convergence.sh builds
# 5-person 2.5D and 2D IMM models, fits perturbed starts and asserts the bounds it states.
add_test(NAME eval_exp1_convergence_quick
         COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/eval/exp1_convergence.sh --quick
                 ${PROJECT_BINARY_DIR}/eval-quick/exp1)
set_tests_properties(eval_exp1_convergence_quick PROPERTIES
                     ENVIRONMENT BIN=${PROJECT_BINARY_DIR}/bin LABELS eval TIMEOUT 900)
