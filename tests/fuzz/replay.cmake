# Every fuzz target's committed corpus replayed as a test of the normal (and the sanitizer)
# build, compiled with the project's compiler and no libFuzzer (replay_main.cpp); label fuzz.
set(_fuzz_dir ${PROJECT_SOURCE_DIR}/tests/fuzz)
add_library(aam25d_fuzz_replay STATIC ${_fuzz_dir}/fuzz_support.cpp ${_fuzz_dir}/replay_main.cpp)
target_link_libraries(aam25d_fuzz_replay PUBLIC aam25d_common)
foreach(pair "record_file;aam25d_common" "model_file;aam25d_fitter"
             "landmark_pts;aam25d_datasets" "landmark_asf;aam25d_datasets"
             "landmark_dat;aam25d_datasets" "landmark_json;aam25d_datasets"
             "calib_yaml;aam25d_calib" "fitter;aam25d_fitter")
  list(GET pair 0 name)
  list(GET pair 1 lib)
  add_executable(fuzz_replay_${name} ${_fuzz_dir}/fuzz_${name}.cpp)
  target_link_libraries(fuzz_replay_${name} PRIVATE aam25d_fuzz_replay ${lib})
  target_include_directories(fuzz_replay_${name} PRIVATE ${_fuzz_dir})
  add_test(NAME FuzzCorpus.${name} COMMAND fuzz_replay_${name} ${_fuzz_dir}/corpus/${name})
  set_tests_properties(FuzzCorpus.${name} PROPERTIES LABELS fuzz)
endforeach()
target_compile_definitions(fuzz_replay_fitter PRIVATE
  AAM25D_FUZZ_FIT_MODEL="${_fuzz_dir}/models/fit_model.aam25d"
  AAM25D_FUZZ_FIT_MODEL_2D="${_fuzz_dir}/models/fit_model_2d.aam25d")
