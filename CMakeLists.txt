cmake_minimum_required(VERSION 3.18)
project(aam25d VERSION 0.1.0 LANGUAGES CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
# Unity build: the sources of a target are compiled in batches of 8, so Eigen, OpenCV and CGAL
# are parsed, and their templates instantiated, once per batch instead of once per file. A full
# build takes about half the CPU time (docs/testing.md), which pays for CI's second, sanitized
# build. Editing one file recompiles its batch; -DCMAKE_UNITY_BUILD=OFF compiles file by file.
set(CMAKE_UNITY_BUILD ON CACHE BOOL "Compile each target's sources in batches")
add_compile_options(-Wall -Wextra -Wno-deprecated-declarations)

option(AAM25D_BUILD_TESTS "Build the GoogleTest suite" ON)
# AddressSanitizer + UndefinedBehaviorSanitizer for the whole build (scripts/test_sanitized.sh).
# Every UB report is fatal, so a test with undefined behaviour fails instead of printing a warning.
# Three UBSan checks are left out because they double the compile time of this template-heavy
# code for little: null (a null dereference is a SEGV, which ASan reports with its stack),
# alignment (Eigen asserts its own alignment; x86 tolerates the rest) and vptr (no polymorphic
# casts of our own).
option(AAM25D_SANITIZE "Build with -fsanitize=address,undefined" OFF)
if(AAM25D_SANITIZE)
  set(AAM25D_SANITIZER_FLAGS -fsanitize=address,undefined -fno-sanitize=null,alignment,vptr
      -fno-sanitize-recover=all -fno-omit-frame-pointer)
  string(REPLACE ";" " " AAM25D_SANITIZER_FLAGS_STRING "${AAM25D_SANITIZER_FLAGS}")
  add_compile_options(${AAM25D_SANITIZER_FLAGS})
  # The instrumentation makes GCC 12 warn about libstdc++'s own std::regex and std::function
  # members (-Wmaybe-uninitialized false positives); the Release build keeps the warning.
  add_compile_options($<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>)
  add_link_options(${AAM25D_SANITIZER_FLAGS})
  # Eigen's index assertions check what ASan checks anyway, and slow Eigen's inner loops.
  add_compile_definitions(EIGEN_NO_DEBUG)
  # Eigen's heap allocator must be the one the prebuilt libraries use. Under -fsanitize=address
  # Eigen switches to its hand-made aligned allocator (it stores the malloc'd pointer 8 bytes
  # before the block), while Debian's libceres.a, built without ASan, uses plain malloc/free.
  # The two disagree on inline functions that both define (an ODR violation), and the linker
  # keeps one copy of each: aam25d-check-synthetic freed by hand a block that Ceres's copy of
  # aligned_malloc had malloc'd, which ASan reported as a heap-buffer-overflow 8 bytes before a
  # 40-byte VectorXd. Plain malloc, as outside the sanitizer (glibc's and ASan's are 16-byte
  # aligned, all Eigen needs without AVX): tests/common/eigen_allocation_test.cpp.
  set(AAM25D_SANITIZER_DEFINES -DEIGEN_MALLOC_ALREADY_ALIGNED=1)
  add_compile_options(${AAM25D_SANITIZER_DEFINES})
  string(APPEND AAM25D_SANITIZER_FLAGS_STRING " ${AAM25D_SANITIZER_DEFINES}")
endif()
option(AAM25D_WITH_DLIB "Build the dlib landmark bootstrapper" ON)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
# The installed package config (cmake/aam25dConfig.cmake.in) finds the same components.
set(AAM25D_OPENCV_COMPONENTS core imgproc imgcodecs calib3d objdetect videoio)
find_package(OpenCV REQUIRED COMPONENTS ${AAM25D_OPENCV_COMPONENTS})
find_package(Ceres REQUIRED)
find_package(CGAL REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Threads REQUIRED)
find_package(ZLIB REQUIRED)  # gzipped calibration files, checked before OpenCV parses them
# libexif (Debian libexif-dev): the focal length a photograph states, for aam25d-fit's camera
# of a photograph nobody calibrated (datasets/exif_focal.h).
find_package(PkgConfig REQUIRED)
pkg_check_modules(EXIF REQUIRED IMPORTED_TARGET libexif)
if(AAM25D_WITH_DLIB)
  find_package(dlib REQUIRED)  # Debian libdlib-dev ships dlibConfig.cmake (dlib::dlib)
endif()

# The Python module (python/, pybind11) when Python and pybind11 are found (Debian python3-dev,
# pybind11-dev; scripts/setup.sh installs them). Its static libraries then need position-
# independent code, to be linked into the module's shared object.
option(AAM25D_BUILD_PYTHON "Build the Python module aam25d (python/)" ON)
if(AAM25D_BUILD_PYTHON)
  # The Debian packages (pybind11, numpy, pytest) serve the system's python3, not one that a
  # version manager put first in PATH.
  if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python3_EXECUTABLE /usr/bin/python3)
  endif()
  find_package(Python3 COMPONENTS Interpreter Development)
  find_package(pybind11 CONFIG)
  if(Python3_FOUND AND pybind11_FOUND)
    set(CMAKE_POSITION_INDEPENDENT_CODE ON)
  else()
    message(STATUS "aam25d: Python 3 development files or pybind11 not found: no Python module")
    set(AAM25D_BUILD_PYTHON OFF)
  endif()
endif()

# Where the embedded default data (canonical mesh, texture) lives in the source tree.
set(AAM25D_DATA_DIR "${CMAKE_CURRENT_SOURCE_DIR}/data")

add_subdirectory(common)
add_subdirectory(datasets)
add_subdirectory(calib)
add_subdirectory(builder)
add_subdirectory(fitter)
if(AAM25D_BUILD_PYTHON)
  add_subdirectory(python)
endif()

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
option(AAM25D_BUILD_EVAL "Build the experiment drivers and their --quick tests (label eval)" ON)
if(AAM25D_BUILD_TESTS AND AAM25D_BUILD_EVAL)
  add_subdirectory(tests/eval)
endif()
