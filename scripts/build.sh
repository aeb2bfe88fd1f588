#!/usr/bin/env bash
# Configures and builds hypotrack into build/ (Release with debug info, Ninja).
# Usage: scripts/build.sh [TARGET...]   (default: everything, the tests included; e.g. `hypotrack`
# for the binary alone)
set -euo pipefail
cd "$(dirname "$0")/.."
cmake -S . -B build -G Ninja >/dev/null
targets=()
for t in "$@"; do targets+=(--target "$t"); done
cmake --build build -j "$(nproc)" "${targets[@]}"
