# aam25d-eval-opencv-aam (opencv_aam_main.cpp): OpenCV's 2D AAM, cv::face::FacemarkAAM from
# opencv_contrib (Debian libopencv-contrib-dev), as an outside peer on IMM. The top level finds
# only the OpenCV modules the product needs; the face module is found here, for this driver only.
find_package(OpenCV REQUIRED COMPONENTS face)
target_link_libraries(aam25d-eval-opencv-aam PRIVATE opencv_face)

# The quick run (25 % split, a few test persons): scripts/eval/opencv_aam_imm.sh --quick.
add_test(NAME eval_opencv_aam_quick
         COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/eval/opencv_aam_imm.sh --quick
                 ${PROJECT_BINARY_DIR}/eval-quick/opencv-aam)
set_tests_properties(eval_opencv_aam_quick PROPERTIES ENVIRONMENT BIN=${PROJECT_BINARY_DIR}/bin
                     LABELS eval TIMEOUT 600)
