#!/usr/bin/env bash
# Installs the Debian packages aam25d needs (skipping what is there) and builds it (Release).
# Usage: scripts/setup.sh [BUILD_DIR [CMAKE_ARGS...]]   (default: build/; later -D options win,
# e.g. scripts/test_sanitized.sh passes its sanitizer build's)
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD_DIR=${1:-build}
shift || true

PACKAGES=(cmake ninja-build g++ pkg-config
  libeigen3-dev libopencv-dev libopencv-contrib-dev opencv-data
  libceres-dev libcgal-dev nlohmann-json3-dev zlib1g-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libdlib-dev libdlib-data libexif-dev
  python3-numpy python3-matplotlib
  python3-dev pybind11-dev python3-pytest
  python3-distributed python3-dask)

missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}"
  SUDO=""
  [ "$(id -u)" -eq 0 ] || SUDO=sudo
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

# Two cores and heavy headers (CGAL, Ceres, OpenCV): two jobs is the most that fits in memory.
JOBS=${AAM25D_JOBS:-$(nproc)}
cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=Release "$@"
cmake --build "$BUILD_DIR" -j "$JOBS"
