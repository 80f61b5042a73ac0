add_library(aam25d_datasets
  exif_focal.cpp
  experiment_measures.cpp
  landmark_io.cpp
  image_folder.cpp
  obj_mesh.cpp
  synthetic_face.cpp
  synthetic_render.cpp
  synthetic_captures.cpp
  model_render.cpp
)
target_link_libraries(aam25d_datasets PUBLIC aam25d_common ${OpenCV_LIBS})
target_link_libraries(aam25d_datasets PRIVATE PkgConfig::EXIF)
target_include_directories(aam25d_datasets PUBLIC ${OpenCV_INCLUDE_DIRS})

# aam25d-synth: the synthetic stereo captures (boards, faces, exact truth) of the default demo.
add_executable(aam25d-synth tools/make_synthetic_captures_main.cpp)
target_link_libraries(aam25d-synth PRIVATE aam25d_datasets aam25d_calib)
target_compile_definitions(aam25d-synth PRIVATE AAM25D_DATA_DIR="${AAM25D_DATA_DIR}")
