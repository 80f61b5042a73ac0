# Experiment 8 (a rig's views fitted at once, scripts/eval/exp8_multiview.sh): the --quick run
# (one UTwente fold, ESFA) asserts its bounds on the rig fits' 3D and 2D errors.
add_test(NAME eval_exp8_multiview_quick
         COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/eval/exp8_multiview.sh --quick
                 ${PROJECT_BINARY_DIR}/eval-quick/exp8)
set_tests_properties(eval_exp8_multiview_quick PROPERTIES ENVIRONMENT BIN=${PROJECT_BINARY_DIR}/bin
                     LABELS eval TIMEOUT 600)
