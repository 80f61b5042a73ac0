# Experiment 6 (talking-face tracking, scripts/eval/exp6_tracking.sh): the --quick run (300
# frames, ESFA) asserts its bounds (share tracked, agreement with dlib, time per frame).
add_test(NAME eval_exp6_tracking_quick
         COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/eval/exp6_tracking.sh --quick
                 ${PROJECT_BINARY_DIR}/eval-quick/exp6)
set_tests_properties(eval_exp6_tracking_quick PROPERTIES ENVIRONMENT BIN=${PROJECT_BINARY_DIR}/bin
                     LABELS eval TIMEOUT 600)
