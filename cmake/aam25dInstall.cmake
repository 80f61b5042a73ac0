# `cmake --install`: the libraries downstream code links (common, fitter), their public headers
# and a CMake package config, so that find_package(aam25d) + aam25d::fitter work:
#   <prefix>/lib/libaam25d_{common,fitter}.a
#   <prefix>/include/aam25d/{common,fitter}/*.h   (included as "fitter/fitter.h", as in the repo)
#   <prefix>/lib/cmake/aam25d/aam25d{Config,ConfigVersion,Targets}.cmake
# The builder, calib and datasets libraries and the tools are not installed.
include(CMakePackageConfigHelpers)

set(AAM25D_INSTALL_INCLUDEDIR ${CMAKE_INSTALL_INCLUDEDIR}/aam25d)
set(AAM25D_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/aam25d)

set_target_properties(aam25d_common PROPERTIES EXPORT_NAME common)
set_target_properties(aam25d_fitter PROPERTIES EXPORT_NAME fitter)
install(TARGETS aam25d_common aam25d_fitter
  EXPORT aam25dTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR}
  INCLUDES DESTINATION ${AAM25D_INSTALL_INCLUDEDIR})

# The public API only (the headers of fitter/, not fitter/internal/): the value types, the
# fitter, the multi-view fitter, the initial estimate and the automatic start, the fitters per
# image size, the tracker, and the model and camera types of common/ they use. Everything else
# (fitter/internal/: FitModel, the normal equations, the policies; the command-line and file
# helpers of common/) is internal and may change between versions.
install(FILES
  ${PROJECT_SOURCE_DIR}/common/camera.h
  ${PROJECT_SOURCE_DIR}/common/error.h
  ${PROJECT_SOURCE_DIR}/common/face_detector.h
  ${PROJECT_SOURCE_DIR}/common/features.h
  ${PROJECT_SOURCE_DIR}/common/landmark_source.h
  ${PROJECT_SOURCE_DIR}/common/landmarks.h
  ${PROJECT_SOURCE_DIR}/common/model.h
  ${PROJECT_SOURCE_DIR}/common/model_file.h
  ${PROJECT_SOURCE_DIR}/common/record_file.h
  ${PROJECT_BINARY_DIR}/common/generated/common/version.h
  DESTINATION ${AAM25D_INSTALL_INCLUDEDIR}/common)
install(FILES
  ${PROJECT_SOURCE_DIR}/fitter/algorithms.h
  ${PROJECT_SOURCE_DIR}/fitter/automatic_start.h
  ${PROJECT_SOURCE_DIR}/fitter/camera_rescale.h
  ${PROJECT_SOURCE_DIR}/fitter/fit_description.h
  ${PROJECT_SOURCE_DIR}/fitter/fitter.h
  ${PROJECT_SOURCE_DIR}/fitter/fitter_cache.h
  ${PROJECT_SOURCE_DIR}/fitter/haar_face_detector.h
  ${PROJECT_SOURCE_DIR}/fitter/initial_estimate.h
  ${PROJECT_SOURCE_DIR}/fitter/shape_start.h
  ${PROJECT_SOURCE_DIR}/fitter/multiview_fitter.h
  ${PROJECT_SOURCE_DIR}/fitter/rig_start.h
  ${PROJECT_SOURCE_DIR}/fitter/size_mode.h
  ${PROJECT_SOURCE_DIR}/fitter/start_candidates.h
  ${PROJECT_SOURCE_DIR}/fitter/tracker.h
  ${PROJECT_SOURCE_DIR}/fitter/types.h
  DESTINATION ${AAM25D_INSTALL_INCLUDEDIR}/fitter)
# dlib's detector and 68-point predictor, where the library is built with them.
if(AAM25D_WITH_DLIB)
  install(FILES
    ${PROJECT_SOURCE_DIR}/fitter/dlib_face_detector.h
    ${PROJECT_SOURCE_DIR}/fitter/dlib_landmark_source.h
    DESTINATION ${AAM25D_INSTALL_INCLUDEDIR}/fitter)
endif()

install(EXPORT aam25dTargets NAMESPACE aam25d:: DESTINATION ${AAM25D_INSTALL_CMAKEDIR})

# The config re-finds what the exported targets link: Eigen, OpenCV and nlohmann_json (public),
# OpenMP where the static fitter library uses it, and dlib where it is built with it.
get_target_property(_aam25d_fitter_libs aam25d_fitter LINK_LIBRARIES)
if("OpenMP::OpenMP_CXX" IN_LIST _aam25d_fitter_libs)
  set(AAM25D_FITTER_OPENMP ON)
else()
  set(AAM25D_FITTER_OPENMP OFF)
endif()
list(JOIN AAM25D_OPENCV_COMPONENTS " " AAM25D_OPENCV_COMPONENTS_SPACED)
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/aam25dConfig.cmake.in
  ${PROJECT_BINARY_DIR}/aam25dConfig.cmake
  INSTALL_DESTINATION ${AAM25D_INSTALL_CMAKEDIR})
# 0.x: a new minor version may break the API.
write_basic_package_version_file(${PROJECT_BINARY_DIR}/aam25dConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/aam25dConfig.cmake ${PROJECT_BINARY_DIR}/aam25dConfigVersion.cmake
  DESTINATION ${AAM25D_INSTALL_CMAKEDIR})
