# Plain benchmark binaries (no framework): each prints a table and exits non-zero on a failed bound.
add_executable(aam25d-bench-texture-pca texture_pca_bench.cpp)
target_link_libraries(aam25d-bench-texture-pca PRIVATE aam25d_builder)
