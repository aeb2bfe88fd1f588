#!/usr/bin/env bash
# Configures and builds hypotrack into build/ with CMakePresets.json's default preset: Ninja,
# RelWithDebInfo as -O2 -g1 (line tables, enough for backtraces, perf and gdb's file:line; full
# -g makes each file take about half as long again to compile).
# Usage: scripts/build.sh [TARGET...]   (default: everything, the tests included; e.g. `hypotrack`
# for the binary alone)
set -euo pipefail
cd "$(dirname "$0")/.."
cmake --preset default >/dev/null
targets=()
for t in "$@"; do targets+=(--target "$t"); done
cmake --build build -j "$(nproc)" "${targets[@]}"
