# Experiment 9 (issue 39, faces in the wild): the quick run of scripts/eval/exp9_wild.sh builds a
# grey 2D AAM and a grey 2.5D model (IMM + --photos) of every 10th LFPW and HELEN photograph,
# fits 25 AFW ones from the automatic start, from dlib's points at the mean shape (2D), without
# the 2.5D model's anchors and from the box alone, scores dlib on them too, and asserts its
# bounds (the scoring, the default fit, the kept shape, the anchors). About 2 minutes.
add_test(NAME eval_exp9_wild_quick
         COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/eval/exp9_wild.sh --quick
                 ${PROJECT_BINARY_DIR}/eval-quick/exp9)
set_tests_properties(eval_exp9_wild_quick PROPERTIES
                     ENVIRONMENT BIN=${PROJECT_BINARY_DIR}/bin LABELS eval TIMEOUT 600)
