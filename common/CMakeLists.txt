configure_file(version.h.in ${CMAKE_CURRENT_BINARY_DIR}/generated/common/version.h @ONLY)

add_library(aam25d_common
  atomic_file.cpp
  camera.cpp
  cli.cpp
  created_folders.cpp
  landmarks.cpp
  landmark_schemes.cpp
  crc32.cpp
  features.cpp
  image_file.cpp
  model_file.cpp
  model_levels.cpp
  model_summary.cpp
  pdm.cpp
  progress.cpp
  statistics.cpp
  record_file.cpp
  scaled_orthographic.cpp
  texture_frame.cpp
  triangle_raster.cpp
  thin_svd.cpp
  warp.cpp
  warp_jacobian.cpp
  contour_slide.cpp
)
target_include_directories(aam25d_common PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
  $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/generated>)
target_link_libraries(aam25d_common PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json ${OpenCV_LIBS})
target_include_directories(aam25d_common PUBLIC ${OpenCV_INCLUDE_DIRS})
