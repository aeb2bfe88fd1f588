#!/usr/bin/env bash
# The test suite: installs dependencies, builds, runs every test with CTest (Vulkan tests run
# on Mesa lavapipe with the Khronos validation layer on).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/build.sh
ctest --test-dir build --output-on-failure -j "$(nproc)" "$@"
