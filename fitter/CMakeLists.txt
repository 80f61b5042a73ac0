# The fitting library downstream trackers link: depends on common/ only, never on builder/.
find_package(OpenMP)
add_library(aam25d_fitter
  fit_model.cpp
  initial_estimate.cpp
  fitter.cpp
  normal_equations.cpp
  pose.cpp
  robust_weights.cpp
  tracker.cpp
)
target_link_libraries(aam25d_fitter PUBLIC aam25d_common)
if(OpenMP_CXX_FOUND)
  target_link_libraries(aam25d_fitter PRIVATE OpenMP::OpenMP_CXX)
endif()
