# Experiment 2 (section 6.2, figure 10): the quick run of scripts/eval/exp2_imm.sh builds a 2.5D
# and a 2D IMM model of persons 01-05, fits persons 01-03 (seen) and 26-27 (unseen) with esfa,
# sfa, po2d, sic2d from the detector and asserts the bounds it states.
add_test(NAME eval_exp2_imm_quick
         COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/eval/exp2_imm.sh --quick
                 ${PROJECT_BINARY_DIR}/eval-quick/exp2)
set_tests_properties(eval_exp2_imm_quick PROPERTIES
                     ENVIRONMENT BIN=${PROJECT_BINARY_DIR}/bin LABELS eval TIMEOUT 900)
