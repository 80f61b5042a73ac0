# Plain benchmark binaries (no framework): each prints a table and exits non-zero on a failed bound.
add_executable(aam25d-bench-texture-pca texture_pca_bench.cpp)
target_link_libraries(aam25d-bench-texture-pca PRIVATE aam25d_builder)

# Fitting speed (paper section 6.6): ms per iteration of the eight algorithms; --quick for CI.
add_executable(aam25d-bench-fit fit_bench.cpp memory_floor.cpp)
target_link_libraries(aam25d-bench-fit PRIVATE aam25d_fitter aam25d_builder)
# The floor splits its pass as the fitter does (fitter/internal/parallel.h: OpenMP).
find_package(OpenMP)
if(OpenMP_CXX_FOUND)
  target_link_libraries(aam25d-bench-fit PRIVATE OpenMP::OpenMP_CXX)
endif()
target_compile_definitions(aam25d-bench-fit PRIVATE AAM25D_DATA_DIR="${AAM25D_DATA_DIR}")
