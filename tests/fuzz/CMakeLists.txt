# libFuzzer targets for the readers and the fitter's entry (docs/fuzzing.md). Opt-in, clang
# only: cmake -DAAM25D_FUZZ=ON -DCMAKE_CXX_COMPILER=clang++ (scripts/fuzz.sh does it all).
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "AAM25D_FUZZ needs clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++")
endif()

# Instrument our libraries too, so coverage guides the fuzzer into the readers and ASan/UBSan see
# their memory. OpenCV, Ceres and the C++ library stay uninstrumented (Debian builds).
set(AAM25D_FUZZ_SANITIZERS "address,undefined" CACHE STRING "sanitizers of the fuzz build")
set(_fuzz_cflags -g -O1 -fno-omit-frame-pointer -fsanitize=${AAM25D_FUZZ_SANITIZERS}
                 -fno-sanitize-recover=undefined)
foreach(lib aam25d_common aam25d_datasets aam25d_calib aam25d_fitter)
  target_compile_options(${lib} PRIVATE ${_fuzz_cflags} -fsanitize=fuzzer-no-link)
endforeach()

add_library(aam25d_fuzz_support STATIC fuzz_support.cpp)
target_link_libraries(aam25d_fuzz_support PUBLIC aam25d_common)
target_compile_options(aam25d_fuzz_support PRIVATE ${_fuzz_cflags} -fsanitize=fuzzer-no-link)

function(aam25d_fuzz_target name)
  add_executable(fuzz_${name} fuzz_${name}.cpp)
  target_link_libraries(fuzz_${name} PRIVATE aam25d_fuzz_support ${ARGN})
  target_compile_options(fuzz_${name} PRIVATE ${_fuzz_cflags} -fsanitize=fuzzer)
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer,${AAM25D_FUZZ_SANITIZERS})
  set_target_properties(fuzz_${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY
                                                 ${PROJECT_BINARY_DIR}/fuzz)
  list(APPEND AAM25D_FUZZ_TARGETS fuzz_${name})
  set(AAM25D_FUZZ_TARGETS ${AAM25D_FUZZ_TARGETS} PARENT_SCOPE)
endfunction()

aam25d_fuzz_target(record_file aam25d_common)
aam25d_fuzz_target(model_file aam25d_fitter)
aam25d_fuzz_target(landmark_pts aam25d_datasets)
aam25d_fuzz_target(landmark_asf aam25d_datasets)
aam25d_fuzz_target(landmark_dat aam25d_datasets)
aam25d_fuzz_target(landmark_json aam25d_datasets)
aam25d_fuzz_target(calib_yaml aam25d_calib)
aam25d_fuzz_target(fitter aam25d_fitter)
target_compile_definitions(fuzz_fitter PRIVATE
  AAM25D_FUZZ_FIT_MODEL="${CMAKE_CURRENT_SOURCE_DIR}/models/fit_model.aam25d"
  AAM25D_FUZZ_FIT_MODEL_2D="${CMAKE_CURRENT_SOURCE_DIR}/models/fit_model_2d.aam25d")

add_custom_target(aam25d_fuzz DEPENDS ${AAM25D_FUZZ_TARGETS})
