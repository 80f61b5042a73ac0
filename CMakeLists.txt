cmake_minimum_required(VERSION 3.18)
project(aam25d VERSION 0.1.0 LANGUAGES CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
add_compile_options(-Wall -Wextra -Wno-deprecated-declarations)

option(AAM25D_BUILD_TESTS "Build the GoogleTest suite" ON)
option(AAM25D_WITH_DLIB "Build the dlib landmark bootstrapper" ON)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
# The installed package config (cmake/aam25dConfig.cmake.in) finds the same components.
set(AAM25D_OPENCV_COMPONENTS core imgproc imgcodecs calib3d objdetect videoio)
find_package(OpenCV REQUIRED COMPONENTS ${AAM25D_OPENCV_COMPONENTS})
find_package(Ceres REQUIRED)
find_package(CGAL REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Threads REQUIRED)
if(AAM25D_WITH_DLIB)
  find_package(dlib REQUIRED)  # Debian libdlib-dev ships dlibConfig.cmake (dlib::dlib)
endif()

# Where the embedded default data (canonical mesh, texture) lives in the source tree.
set(AAM25D_DATA_DIR "${CMAKE_CURRENT_SOURCE_DIR}/data")

add_subdirectory(common)
add_subdirectory(datasets)
add_subdirectory(calib)
add_subdirectory(builder)
add_subdirectory(fitter)

# libFuzzer targets of the readers and the fitter (clang only; scripts/fuzz.sh, docs/fuzzing.md).
option(AAM25D_FUZZ "Build the libFuzzer targets in tests/fuzz (clang)" OFF)
if(AAM25D_FUZZ)
  add_subdirectory(tests/fuzz)
endif()

# cmake --install: libraries common + fitter, their headers, find_package(aam25d) config.
include(GNUInstallDirs)
include(cmake/aam25dInstall.cmake)

if(AAM25D_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

option(AAM25D_BUILD_BENCHMARKS "Build benchmarks" ON)
if(AAM25D_BUILD_BENCHMARKS)
  add_subdirectory(tests/bench)
endif()

# The experiment drivers of docs/results.md (scripts/eval/); their --quick runs are tests.
if(AAM25D_BUILD_TESTS)
  add_subdirectory(tests/eval)
endif()
