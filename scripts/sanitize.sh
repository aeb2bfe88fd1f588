#!/usr/bin/env bash
# The sanitizer runs (docs/hardening.md), at nice 19 since the cores are shared; CI keeps to the
# normal build. Usage: scripts/sanitize.sh [asan|tsan|all] [extra ctest args...]
#   asan  the whole suite under AddressSanitizer + LeakSanitizer + UBSan (build-asan/;
#         Vulkan on lavapipe with the validation layer on, as in the normal suite)
#   tsan  the threaded parts (Embree tile workers, CPU reductions, batch workers (--jobs), the
#         CLI commands that drive them, synth's TBB loops) under ThreadSanitizer (build-tsan/)
# Each prints ctest's summary and the wall time; any sanitizer report fails its test.
set -euo pipefail
cd "$(dirname "$0")/.."
which=${1:-all}
[ $# -gt 0 ] && shift
jobs=$(nproc)
run() {
  local preset=$1; shift
  local start=$SECONDS
  nice -n 19 cmake --preset "$preset" >/dev/null
  nice -n 19 cmake --build --preset "$preset" -j "$jobs" >/dev/null
  nice -n 19 ctest --preset "$preset" -j "$jobs" "$@"
  echo "sanitize.sh: $preset: build and tests took $((SECONDS - start)) s"
}
case "$which" in
  asan) run asan "$@" ;;
  tsan) run tsan "$@" ;;
  all) run asan "$@"; run tsan "$@" ;;
  *) echo "sanitize.sh: unknown run '$which' (asan, tsan or all)" >&2; exit 2 ;;
esac
