#!/usr/bin/env bash
# The test suite again, built with AddressSanitizer + UndefinedBehaviorSanitizer in build-asan/
# (-O2, assertions on; CMake option AAM25D_SANITIZE; docs/testing.md). Any sanitizer report
# fails the test that triggered it, tools run by the tests included (they are built the same
# way). AAM25D_TEST_QUICK=1 makes the slowest tests use their quick settings (fewer trials,
# frames or angles), so that this run fits in CI time on two cores. Every unit and integration
# test runs; the experiment reruns (label eval, scripts/eval/) and the benchmarks are left to
# scripts/test.sh: instrumented, they would add about 15 minutes of CPU (docs/testing.md). The
# Python module is left out too: an instrumented extension needs the sanitizer runtime preloaded
# into python3.
#
#   scripts/test_sanitized.sh [CTEST_ARGS...]      e.g. -R Fitter
set -euo pipefail
cd "$(dirname "$0")/.."
# No debug info by default: reports name the functions (the symbols stay), and the build is a
# fifth faster. AAM25D_SANITIZE_OPT="-O2 -g1" gives file:line in the stacks.
bash scripts/setup.sh build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="${AAM25D_SANITIZE_OPT:--O2}" -DAAM25D_SANITIZE=ON \
  -DAAM25D_BUILD_BENCHMARKS=OFF -DAAM25D_BUILD_EVAL=OFF -DAAM25D_BUILD_PYTHON=OFF

# exitcode=99: a tool that a test expects to fail with 1 must not pass because ASan exited 1.
# allocator_may_return_null=1: an allocation too large throws std::bad_alloc, as without ASan.
export ASAN_OPTIONS="detect_leaks=1:exitcode=99:allocator_may_return_null=1:check_initialization_order=1:strict_init_order=1${ASAN_OPTIONS:+:$ASAN_OPTIONS}"
export LSAN_OPTIONS="suppressions=$PWD/tests/sanitizer/lsan.supp:print_suppressions=0"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1:exitcode=99"
export AAM25D_TEST_QUICK=1
# Three jobs on two cores: the tools' start-up (instrumented, 0.7 s) leaves a core idle otherwise.
ctest --test-dir build-asan --output-on-failure -j "${AAM25D_TEST_JOBS:-3}" --timeout 900 -LE eval "$@"
