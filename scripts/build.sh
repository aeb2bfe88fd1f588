#!/usr/bin/env bash
# Configures and builds hypotrack into build/ (CMakePresets.json's default: -O2 with debug line
# tables only, -g1, which backtraces, perf and gdb's file:line need; full -g costs about half as
# much compile time again).
# Usage: scripts/build.sh [TARGET...]   (default: everything, the tests included; e.g. `hypotrack`
# for the binary alone)
set -euo pipefail
cd "$(dirname "$0")/.."
cmake --preset default >/dev/null
targets=()
for t in "$@"; do targets+=(--target "$t"); done
cmake --build build -j "$(nproc)" "${targets[@]}"
