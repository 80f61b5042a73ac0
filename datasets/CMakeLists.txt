add_library(aam25d_datasets
  landmark_io.cpp
  image_folder.cpp
  obj_mesh.cpp
  synthetic_face.cpp
  synthetic_render.cpp
  synthetic_captures.cpp
  model_render.cpp
)
target_link_libraries(aam25d_datasets PUBLIC aam25d_common ${OpenCV_LIBS})
target_include_directories(aam25d_datasets PUBLIC ${OpenCV_INCLUDE_DIRS})
# dlib's 68-point landmarks: the builder's bootstrap and aam25d-fit --init dlib.
if(AAM25D_WITH_DLIB)
  target_sources(aam25d_datasets PRIVATE dlib_face_detector.cpp dlib_landmark_source.cpp)
  target_link_libraries(aam25d_datasets PRIVATE dlib::dlib)
  target_compile_definitions(aam25d_datasets PUBLIC AAM25D_WITH_DLIB=1)
endif()

# aam25d-synth: the synthetic stereo captures (boards, faces, exact truth) of the default demo.
add_executable(aam25d-synth tools/make_synthetic_captures_main.cpp)
target_link_libraries(aam25d-synth PRIVATE aam25d_datasets aam25d_calib)
target_compile_definitions(aam25d-synth PRIVATE AAM25D_DATA_DIR="${AAM25D_DATA_DIR}")
