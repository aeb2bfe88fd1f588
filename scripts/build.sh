#!/usr/bin/env bash
# Configures and builds hypotrack into build/ (Release with debug info, Ninja). Extra args go to cmake.
set -euo pipefail
cd "$(dirname "$0")/.."
cmake -S . -B build -G Ninja "$@" >/dev/null
cmake --build build -j "$(nproc)"
