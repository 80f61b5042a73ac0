# Experiment drivers behind scripts/eval/ (issue: reproduce the paper's evaluation): one
# aam25d-eval-NAME binary per NAME_main.cpp. Their CI runs (--quick, asserting bounds) are
# registered by the NAME.cmake file beside each driver script's binary.
file(GLOB eval_mains CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_main.cpp)
foreach(main ${eval_mains})
  get_filename_component(stem ${main} NAME_WE)
  string(REGEX REPLACE "_main$" "" name ${stem})
  string(REPLACE "_" "-" name ${name})
  add_executable(aam25d-eval-${name} ${main})
  target_link_libraries(aam25d-eval-${name} PRIVATE aam25d_fitter aam25d_builder aam25d_datasets)
  target_include_directories(aam25d-eval-${name} PRIVATE ${PROJECT_SOURCE_DIR})
  set_target_properties(aam25d-eval-${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
endforeach()
file(GLOB eval_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cmake)
foreach(t ${eval_tests})
  include(${t})
endforeach()
# The quick reruns are the suite's longest tests (20-70 s, each a chain of tools on one core):
# started last, as a fresh tree without timings orders them, one of them ran alone at the end.
get_property(eval_test_names DIRECTORY PROPERTY TESTS)
if(eval_test_names)
  set_tests_properties(${eval_test_names} PROPERTIES COST 100)
endif()
