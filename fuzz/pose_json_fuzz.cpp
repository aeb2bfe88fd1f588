// Initial poses for `track --init POSE.json` (track/tracker.hpp: channels and/or Roberts' DOFs),
// against the CMU 01_01 skeleton of the BVH target's seed (hierarchy and two frames). The reader
// takes a path, so each input goes through one scratch file.
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <unistd.h>

#include "fuzz_target.hpp"
#include "hypotrack/track/tracker.hpp"

namespace {

const std::filesystem::path& scratch_file() {
  static const std::filesystem::path p = std::filesystem::temp_directory_path() /
                                         ("hypotrack-pose-fuzz-" + std::to_string(getpid()) + ".json");
  static const int cleanup = std::atexit([] { std::filesystem::remove(p); });
  (void)cleanup;
  return p;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto& file = scratch_file();
  std::ofstream(file, std::ios::binary | std::ios::trunc).write(reinterpret_cast<const char*>(data),
                                                                 static_cast<std::streamsize>(size));
  return hypotrack::fuzz::accept_or_error(data, size, [&](std::string_view) {
    hypotrack::initial_pose_from_json(file, std::string(HYPOTRACK_FUZZ_DIR) + "/corpus/bvh/seed_cmu_01_01_forward_jumps.bvh");
  });
}
