#!/usr/bin/env bash
# Sets up and builds (idempotent), then runs the whole test suite: unit tests and the
# integration tests on the real data in ../shared/data (or $AAM25D_DATA).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh build
ctest --test-dir build --output-on-failure -j "${AAM25D_TEST_JOBS:-2}" --timeout 900
