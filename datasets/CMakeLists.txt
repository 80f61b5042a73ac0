add_library(aam25d_datasets
  landmark_io.cpp
  image_folder.cpp
)
target_link_libraries(aam25d_datasets PUBLIC aam25d_common ${OpenCV_LIBS})
target_include_directories(aam25d_datasets PUBLIC ${OpenCV_INCLUDE_DIRS})
