#!/usr/bin/env bash
# The sanitizer runs (docs/hardening.md), at nice 19 since the cores are shared; CI keeps to the
# normal build. Usage: scripts/sanitize.sh [asan|tsan|all] [extra ctest args...]
#   asan  the whole suite under AddressSanitizer + LeakSanitizer + UBSan (build-asan/;
#         Vulkan on lavapipe with the validation layer on, as in the normal suite)
#   tsan  the threaded parts (Embree workers, CPU reductions, batch workers (--jobs), the
#         CLI commands that drive them, synth's TBB loops) under ThreadSanitizer (build-tsan/),
#         with Debian's oneTBB source built instrumented (build-tsan/onetbb/) loaded in place
# Each prints ctest's summary and the wall time; any sanitizer report fails its test.
set -euo pipefail
cd "$(dirname "$0")/.."
which=${1:-all}
[ $# -gt 0 ] && shift
jobs=$(nproc)

# TSan sees only instrumented code, and oneTBB hands each task over inside libtbb.so: with the
# system's uninstrumented copy every value a loop body reads looks raced. So the tsan run builds
# Debian's own oneTBB source (the installed version) with TBB_SANITIZE=thread, about a minute,
# and loads it in place of the system library (same soname and ABI; Embree then uses it too).
instrumented_tbb() {
  local dir=build-tsan/onetbb
  if [ ! -e "$dir/lib/libtbb.so.12" ]; then
    local version
    version=$(dpkg-query -W -f='${source:Version}' libtbb12)
    if ! grep -rqs "^Types: deb-src\|^deb-src" /etc/apt/sources.list /etc/apt/sources.list.d/; then
      [ "$(id -u)" -eq 0 ] || { echo "sanitize.sh: need root to add Debian's source lists" >&2; exit 1; }
      if [ -f /etc/apt/sources.list.d/debian.sources ]; then
        sed 's/^Types: deb$/Types: deb-src/' /etc/apt/sources.list.d/debian.sources >/etc/apt/sources.list.d/hypotrack-src.sources
      else
        sed -n 's/^deb /deb-src /p' /etc/apt/sources.list >/etc/apt/sources.list.d/hypotrack-src.list
      fi
      apt-get update -qq
    fi
    rm -rf "$dir" && mkdir -p "$dir"
    (cd "$dir" && apt-get source -qq --download-only "onetbb=$version" >/dev/null 2>&1 && tar xf onetbb_*.orig.tar.*)
    nice -n 19 cmake -S "$dir"/oneTBB-* -B "$dir/build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DTBB_SANITIZE=thread \
      -DTBB_TEST=OFF -DTBB_EXAMPLES=OFF -DTBBMALLOC_BUILD=OFF -DTBB_STRICT=OFF >/dev/null
    nice -n 19 cmake --build "$dir/build" -j "$jobs" --target tbb >/dev/null
    mkdir -p "$dir/lib" && cp -P "$dir"/build/*/libtbb.so* "$dir/lib/"
  fi
  echo "$PWD/$dir/lib"
}

run() {
  local preset=$1; shift
  local start=$SECONDS
  nice -n 19 cmake --preset "$preset" >/dev/null
  nice -n 19 cmake --build --preset "$preset" -j "$jobs" >/dev/null
  if [ "$preset" = tsan ]; then
    LD_LIBRARY_PATH=$(instrumented_tbb) nice -n 19 ctest --preset "$preset" -j "$jobs" "$@"
  else
    nice -n 19 ctest --preset "$preset" -j "$jobs" "$@"
  fi
  echo "sanitize.sh: $preset: build and tests took $((SECONDS - start)) s"
}
case "$which" in
  asan) run asan "$@" ;;
  tsan) run tsan "$@" ;;
  all) run asan "$@"; run tsan "$@" ;;
  *) echo "sanitize.sh: unknown run '$which' (asan, tsan or all)" >&2; exit 2 ;;
esac
