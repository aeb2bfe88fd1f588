#!/usr/bin/env bash
# Unit tests under ASan + UBSan + LeakSanitizer without the whole instrumented test build
# (docs/hardening.md, "ASan + UBSan + LeakSanitizer"): each test is compiled by clang-14 and
# linked with the fuzz build's instrumented library (cmake --preset fuzz: the whole library, as
# the pose_json target needs it), then run with the asan preset's options. At nice 19, two
# compiles at a time. Prints each test's result.
# Usage: scripts/asan-unit.sh            (builds build-fuzz/libhypotrack.a where it is missing or old)
set -euo pipefail
cd "$(dirname "$0")/.."
root=$PWD out=build-fuzz/asan-unit
nice -n 19 cmake --preset fuzz >/dev/null
nice -n 19 cmake --build build-fuzz -j 2 --target pose_json_fuzz >/dev/null
# A fuzz target's libraries (its libFuzzer flag is a link flag, left out): the library, relative
# to build-fuzz/ and first, then the system's by absolute path.
libs=$(sed -n '/^build fuzz\/pose_json_fuzz:/,/^$/s/^ *LINK_LIBRARIES = //p' build-fuzz/build.ninja)
mkdir -p "$out"
tests=(tests/io/bvh_test.cpp tests/io/calibration_test.cpp tests/model/skeleton_test.cpp tests/model/pose_test.cpp
       tests/model/camera_test.cpp tests/model/body_model_test.cpp tests/model/auto_mapping_test.cpp
       tests/keypoints/openpose_import_test.cpp tests/keypoints/trc_test.cpp tests/eval/eval_test.cpp
       tests/keypoints/model_keypoints_test.cpp tests/observe/edges_test.cpp tests/observe/colour_bins_test.cpp
       tests/likelihood/scorer_test.cpp tests/likelihood/config_test.cpp tests/likelihood/keypoint_cue_test.cpp
       tests/init/visual_hull_test.cpp tests/init/silhouette_init_test.cpp tests/init/initialise_test.cpp
       tests/render/render_backends_test.cpp)
build() {   # build TEST.cpp
  local src=$1 name
  name=$(basename "$src" .cpp)
  # shellcheck disable=SC2086
  nice -n 19 clang++-14 -O1 -g -DNDEBUG -std=c++20 -fsanitize=fuzzer-no-link -fsanitize=address,undefined \
    -fno-sanitize-recover=undefined -fno-omit-frame-pointer -Iinclude -Itests -Isrc -isystem /usr/include/opencv4 \
    -Ibuild-fuzz/generated -DHYPOTRACK_DATA_DIR=\"$root/data\" -DHYPOTRACK_SHARED_DATA=\"$root/../shared/data\" \
    -DHYPOTRACK_CLI=\"$root/build/hypotrack\" "$src" -o "$out/$name" -Wl,--start-group build-fuzz/$libs -Wl,--end-group -lgtest -lgtest_main -lgmock -lpthread
}
export -f build
export root out libs
printf '%s\n' "${tests[@]}" | xargs -P 2 -I{} bash -c 'build "$1"' _ {}
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:detect_stack_use_after_return=1
export LSAN_OPTIONS=suppressions=$root/scripts/lsan.supp:print_suppressions=0 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
failed=0
for t in "${tests[@]}"; do
  name=$(basename "$t" .cpp)
  if nice -n 19 "$out/$name" >"$out/$name.log" 2>&1; then echo "$name: $(grep '^\[  PASSED  \]' "$out/$name.log")"
  else echo "$name: FAILED (see $out/$name.log)"; failed=1; fi
done
exit $failed
