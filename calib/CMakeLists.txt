add_library(aam25d_calib
  calibration_io.cpp
  calibration_text.cpp
  chessboard.cpp
  opencv_text_check.cpp
  rig_calibration.cpp
  triangulation.cpp
)
target_link_libraries(aam25d_calib PUBLIC aam25d_common aam25d_datasets ${OpenCV_LIBS} Ceres::ceres
  PRIVATE ZLIB::ZLIB)
