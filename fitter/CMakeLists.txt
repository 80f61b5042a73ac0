# The fitting library arrives with the fitting issue; it depends on common/ only.
add_library(aam25d_fitter fitter_placeholder.cpp)
target_link_libraries(aam25d_fitter PUBLIC aam25d_common)
