# Experiment 4 (3D shape recovery, scripts/eval/exp4_shape3d.sh): the --quick run asserts its
# bounds (synthetic and UTwente eq. 50 errors) and fails when one is violated.
add_test(NAME eval_exp4_shape3d_quick
         COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/eval/exp4_shape3d.sh --quick
                 ${PROJECT_BINARY_DIR}/eval-quick/exp4)
set_tests_properties(eval_exp4_shape3d_quick PROPERTIES ENVIRONMENT BIN=${PROJECT_BINARY_DIR}/bin
                     LABELS eval TIMEOUT 600)
