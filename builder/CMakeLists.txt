add_library(aam25d_builder
  aam2d_builder.cpp
  aam_landmark_source.cpp
  appearance_builder.cpp
  base_mesh.cpp
  base_pose.cpp
  box_relations.cpp
  contour_landmarks.cpp
  expression_shapes.cpp
  gpa.cpp
  model_comparison.cpp
  model_plausibility.cpp
  model_pictures.cpp
  monocular_textures.cpp
  multiview_reconstruction.cpp
  nrsfm.cpp
  pdm_landmark_fit.cpp
  photo_fit.cpp
  photograph_textures.cpp
  prior_selection.cpp
  shape_model_builder.cpp
  shape_model_2d.cpp
  shape_pca.cpp
  stereo_shapes.cpp
  training_fits.cpp
  training_textures.cpp
  texture_blocks.cpp
  texture_pca.cpp
)
# The builder runs the fitter on its training images (robust scale, detector box relation).
target_link_libraries(aam25d_builder PUBLIC aam25d_common aam25d_calib aam25d_datasets
  aam25d_fitter CGAL::CGAL)
# The prior selection fits held-out images in parallel (one single-threaded fit per thread).
find_package(OpenMP)
if(OpenMP_CXX_FOUND)
  target_link_libraries(aam25d_builder PRIVATE OpenMP::OpenMP_CXX)
endif()

function(aam25d_tool name source)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE aam25d_builder)
endfunction()

# dlib 68-point landmarks bootstrap the builder's 2D landmarks (optional: AAM25D_WITH_DLIB).
if(AAM25D_WITH_DLIB)
  aam25d_tool(aam25d-landmark tools/landmark_main.cpp)
endif()
# aam25d_build_tool: aam25d-build's run, for its main and the Python module (aam25d.build).
add_library(aam25d_build_tool STATIC tools/build_tool.cpp)
target_link_libraries(aam25d_build_tool PUBLIC aam25d_builder)
aam25d_tool(aam25d-build tools/build_main.cpp)
target_link_libraries(aam25d-build PRIVATE aam25d_build_tool)
aam25d_tool(aam25d-inspect tools/inspect_main.cpp)
aam25d_tool(aam25d-check-synthetic tools/check_synthetic_main.cpp)
