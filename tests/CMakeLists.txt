find_package(GTest REQUIRED)
include(GoogleTest)

# Tests find the real data through AAM25D_DATA (default: ../shared/data beside the repository).
set(AAM25D_SHARED_DATA "${PROJECT_SOURCE_DIR}/../shared/data")

# One test binary per library folder; each test file mirrors the unit it tests.
function(aam25d_test_folder folder)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/*_test.cpp)
  if(NOT sources)
    return()
  endif()
  set(target ${folder}_tests)
  file(GLOB helpers CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/*_fixture.cpp)
  add_executable(${target} ${sources} ${helpers} test_data.cpp)
  target_link_libraries(${target} PRIVATE ${ARGN} GTest::gtest GTest::gtest_main)
  target_include_directories(${target} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${target} PRIVATE
    AAM25D_DEFAULT_SHARED_DATA="${AAM25D_SHARED_DATA}"
    AAM25D_REPO_DATA="${AAM25D_DATA_DIR}"
    AAM25D_TOOLS_DIR="${PROJECT_BINARY_DIR}/bin"
    AAM25D_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  if(AAM25D_SANITIZE)
    # The sanitizer build's test code at -O1 (after the build type's -O2: the last one wins): a
    # third less compile time for the test binaries, the largest part of that build; the
    # libraries and tools they test keep -O2.
    target_compile_options(${target} PRIVATE -O1)
  endif()
  set(props LABELS ${folder})
  if(folder STREQUAL "fitter")
    list(APPEND props FIXTURES_REQUIRED fit_model)
  endif()
  gtest_discover_tests(${target} DISCOVERY_TIMEOUT 60 PROPERTIES ${props})
endfunction()

aam25d_test_folder(common aam25d_common aam25d_datasets)
aam25d_test_folder(datasets aam25d_datasets aam25d_fitter)
# datasets/exif_focal_test.cpp writes the EXIF data it reads back.
target_link_libraries(datasets_tests PRIVATE PkgConfig::EXIF)
aam25d_test_folder(calib aam25d_calib)
aam25d_test_folder(builder aam25d_builder)
aam25d_test_folder(integration aam25d_builder)
# The fitter tests build feature appearance models in-process (fit_fixture.h), hence the builder.
aam25d_test_folder(fitter aam25d_fitter aam25d_datasets aam25d_builder aam25d_fit_tool)
# The hand-vectorised kernels' portable path, which an AVX2 machine never runs otherwise
# (common/cpu_features.h): the kernel and normal-equation tests once more without them.
add_test(NAME fitter_portable_kernels
  COMMAND fitter_tests --gtest_filter=BasisKernels*:*NormalEquations*)
set_tests_properties(fitter_portable_kernels PROPERTIES
  ENVIRONMENT AAM25D_PORTABLE_KERNELS=1 LABELS fitter FIXTURES_REQUIRED fit_model)

# integration/install_test.cpp installs this build tree into a scratch prefix and builds
# tests/install_consumer against it: the installed libraries must be built, and the test needs
# the tree, the toolchain and the install layout.
target_compile_definitions(integration_tests PRIVATE
  AAM25D_BUILD_DIR="${PROJECT_BINARY_DIR}"
  AAM25D_CMAKE_COMMAND="${CMAKE_COMMAND}"
  AAM25D_CMAKE_GENERATOR="${CMAKE_GENERATOR}"
  AAM25D_CXX_COMPILER="${CMAKE_CXX_COMPILER}"
  AAM25D_INSTALL_INCLUDEDIR="${AAM25D_INSTALL_INCLUDEDIR}"
  AAM25D_INSTALL_CMAKEDIR="${AAM25D_INSTALL_CMAKEDIR}"
  # A sanitized library needs its consumer compiled the same way: the sanitizer runtimes, and
  # Eigen's allocator, which under -fsanitize=address aligns by hand and frees accordingly.
  AAM25D_CONSUMER_FLAGS="$<$<BOOL:${AAM25D_SANITIZE}>:${AAM25D_SANITIZER_FLAGS_STRING}>")
add_dependencies(integration_tests aam25d_common aam25d_fitter)

# The fitter tests share one small model built by the tools; ctest builds it first, once.
set(AAM25D_FIT_FIXTURE_DIR "${PROJECT_BINARY_DIR}/test-fixtures/fit-model")
target_compile_definitions(fitter_tests PRIVATE AAM25D_FIT_FIXTURE_DIR="${AAM25D_FIT_FIXTURE_DIR}")
add_test(NAME fitter_fixture_model
  COMMAND ${CMAKE_COMMAND} -E rm -rf ${AAM25D_FIT_FIXTURE_DIR}
  COMMAND_EXPAND_LISTS)
add_test(NAME fitter_fixture_model_build
  COMMAND fitter_tests --gtest_filter=FitFixture.Builds)
# COST: a fresh build tree has no timings of earlier runs, and ctest then starts tests in the
# order they were defined; the fixture (minutes under the sanitizers) gates every fitter test,
# so it goes first.
set_tests_properties(fitter_fixture_model PROPERTIES FIXTURES_SETUP fit_model_clean COST 10000)
set_tests_properties(fitter_fixture_model_build PROPERTIES FIXTURES_SETUP fit_model
  FIXTURES_REQUIRED fit_model_clean COST 9999)

# The Python module's pytest suite (tests/python), on the fitter tests' fixture model.
if(AAM25D_BUILD_PYTHON)
  # python_batch, python_build_dask: aam25d-batch and aam25d-build-dask on a real Dask cluster
  # (a scheduler and two worker processes).
  foreach(pair "python_module;test_aam25d.py" "python_batch;test_batch.py"
               "python_build_dask;test_build_dask.py")
    list(GET pair 0 name)
    list(GET pair 1 file)
    add_test(NAME ${name}
      COMMAND ${Python3_EXECUTABLE} -m pytest -q -s -p no:cacheprovider
              ${CMAKE_CURRENT_SOURCE_DIR}/python/${file})
    set_tests_properties(${name} PROPERTIES
      ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;AAM25D_FIT_MODEL=${AAM25D_FIT_FIXTURE_DIR}/face.aam25d;AAM25D_TOOLS_DIR=${PROJECT_BINARY_DIR}/bin;AAM25D_DEFAULT_SHARED_DATA=${AAM25D_SHARED_DATA};MPLBACKEND=Agg"
      FIXTURES_REQUIRED fit_model LABELS python)
  endforeach()
  add_dependencies(fitter_tests aam25d_python aam25d_batch)
endif()

# Tests that drive the command-line tools need them built first.
foreach(pair "calib_tests;aam25d-calib" "builder_tests;aam25d-landmark"
             "integration_tests;aam25d-build;aam25d-calib;aam25d-inspect;aam25d-synth;aam25d-check-synthetic;aam25d-fit;aam25d-landmark"
             "fitter_tests;aam25d-build;aam25d-synth;aam25d-fit;aam25d-landmark")
  list(GET pair 0 test_target)
  list(SUBLIST pair 1 -1 tools)
  foreach(tool ${tools})
    if(TARGET ${test_target} AND TARGET ${tool})
      add_dependencies(${test_target} ${tool})
    endif()
  endforeach()
endforeach()
# Under CI=true, missing real data fails a test binary instead of skipping its tests.
add_test(NAME CiData.MissingDataFailsTheIntegrationTests
  COMMAND ${CMAKE_COMMAND} -DBINARY=$<TARGET_FILE:integration_tests> -DFILTER=ImmBuild.*
          -P ${CMAKE_CURRENT_SOURCE_DIR}/ci_requires_data.cmake)
set_tests_properties(CiData.MissingDataFailsTheIntegrationTests PROPERTIES LABELS integration)
include(${CMAKE_CURRENT_SOURCE_DIR}/fuzz/replay.cmake)

# ctest starts the longest tests first when it knows their times from earlier runs
# (Testing/Temporary/CTestCostData.txt); a fresh tree (CI) has none and starts them in the order
# they were defined, which leaves a core idle behind the last long ones. A new tree starts from
# times measured on a 2-core machine (tests/ctest_costs/, the file ctest wrote there; to refresh,
# copy it back after a full run). Only the order depends on it: a test it lacks runs as well.
set(AAM25D_CTEST_COSTS "${PROJECT_BINARY_DIR}/Testing/Temporary/CTestCostData.txt")
if(NOT EXISTS "${AAM25D_CTEST_COSTS}")
  if(AAM25D_SANITIZE)
    set(costs_seed sanitized)
  else()
    set(costs_seed release)
  endif()
  configure_file(${CMAKE_CURRENT_SOURCE_DIR}/ctest_costs/${costs_seed}.txt
    "${AAM25D_CTEST_COSTS}" COPYONLY)
endif()
