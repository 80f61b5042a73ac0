# Experiment 7 (issue 14, unseen persons): the quick run of scripts/eval/exp7_unseen.sh builds
# 2.5D and 2D IMM models in 2 folds of persons 01-12, fits each fold's unseen persons with ESFA
# and SIC 2D at the model's prior weight and at --prior 0, and asserts that the prior helps.
add_test(NAME eval_exp7_unseen_quick
         COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/eval/exp7_unseen.sh --quick
                 ${PROJECT_BINARY_DIR}/eval-quick/exp7)
set_tests_properties(eval_exp7_unseen_quick PROPERTIES
                     ENVIRONMENT BIN=${PROJECT_BINARY_DIR}/bin LABELS eval TIMEOUT 900)
