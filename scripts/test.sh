#!/usr/bin/env bash
# The test suite: installs dependencies, builds, runs every test with CTest (Vulkan tests run
# on Mesa lavapipe with the Khronos validation layer on). Extra arguments go to ctest, e.g.
# `-LE slow` for the fast set, `-L unit`, `-L cli` or `-R bvh` (labels: tests/CMakeLists.txt).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/build.sh
ctest --test-dir build --output-on-failure -j "$(nproc)" "$@"
