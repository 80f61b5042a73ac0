add_library(aam25d_calib
  calibration_io.cpp
  calibration_text.cpp
  chessboard.cpp
  opencv_text_check.cpp
  rig_calibration.cpp
  triangulation.cpp
)
target_link_libraries(aam25d_calib PUBLIC aam25d_common ${OpenCV_LIBS} Ceres::ceres
  PRIVATE ZLIB::ZLIB)

# aam25d-calib: chessboard stereo calibration of a rig (reads image folders through datasets/).
add_executable(aam25d-calib tools/calib_main.cpp)
target_link_libraries(aam25d-calib PRIVATE aam25d_calib aam25d_datasets)
