# The fitting library downstream trackers link: depends on common/ only, never on builder/. Its
# public headers (installed: cmake/aam25dInstall.cmake) sit in fitter/, the internal ones (the
# fitting core, the policies, the model's precomputed form) in fitter/internal/.
find_package(OpenMP)
add_library(aam25d_fitter
  algorithms.cpp
  automatic_start.cpp
  camera_rescale.cpp
  fit_description.cpp
  fitter.cpp
  fitter_cache.cpp
  haar_face_detector.cpp
  initial_estimate.cpp
  shape_start.cpp
  multiview_fitter.cpp
  rig_start.cpp
  size_mode.cpp
  start_candidates.cpp
  tracker.cpp
  internal/appearance_policy.cpp
  internal/basis_kernels.cpp
  internal/constraint_2d3d.cpp
  internal/fit_driver.cpp
  internal/fit_model.cpp
  internal/gradient_policy.cpp
  internal/inverse_compositional.cpp
  internal/iteration_25d.cpp
  internal/landmark_anchors.cpp
  internal/normal_equations.cpp
  internal/parameter_prior.cpp
  internal/pose.cpp
  internal/robust_weighting.cpp
  internal/robust_weights.cpp
  internal/shape2d.cpp
  internal/vertex_terms.cpp
  internal/warp_evaluation.cpp
)
target_link_libraries(aam25d_fitter PUBLIC aam25d_common)
# dlib's HOG detector and 68-point predictor: the automatic start's first choice and the
# builder's landmark bootstrap (optional; without it the start is the cascade's alone).
if(AAM25D_WITH_DLIB)
  target_sources(aam25d_fitter PRIVATE dlib_face_detector.cpp dlib_landmark_source.cpp)
  target_link_libraries(aam25d_fitter PRIVATE dlib::dlib)
  target_compile_definitions(aam25d_fitter PUBLIC AAM25D_WITH_DLIB=1)
endif()
if(OpenMP_CXX_FOUND)
  target_link_libraries(aam25d_fitter PRIVATE OpenMP::OpenMP_CXX)
endif()
# Params::threads is the only parallelism of a fit: Eigen must not start its own OpenMP teams
# inside the fitter's products (a "single-threaded" fit would otherwise use every core).
target_compile_definitions(aam25d_fitter PRIVATE EIGEN_DONT_PARALLELIZE)

# aam25d-fit: images, folders and videos -> landmarks, 3D shape, pose (JSON, .pts, overlays).
# The output writers live with the tool, so the library stays lean and free of datasets/; they
# are a library of their own (not installed) for the tool and its unit tests.
add_library(aam25d_fit_tool STATIC tools/fit_context.cpp tools/fit_images.cpp
  tools/fit_inputs.cpp tools/fit_options.cpp tools/fit_output.cpp tools/fit_session.cpp tools/fit_summary.cpp
  tools/fit_videos.cpp tools/rig_fit.cpp tools/rig_videos.cpp tools/video_run.cpp)
target_link_libraries(aam25d_fit_tool PUBLIC aam25d_fitter aam25d_datasets aam25d_calib)
add_executable(aam25d-fit tools/fit_main.cpp)
# calib/: reading the user's camera (--camera).
target_link_libraries(aam25d-fit PRIVATE aam25d_fit_tool aam25d_datasets aam25d_calib)
