#pragma once
// BVH motion capture: read any hierarchy like the CMU files, write it back.
#include <filesystem>
#include <span>
#include <vector>

#include "hypotrack/model/skeleton.hpp"

namespace hypotrack {

struct Motion {
  double frame_time = 1.0 / 120.0;   // seconds per frame
  int frame_count = 0;
  int channel_count = 0;
  std::vector<double> values;        // frame_count × channel_count, row per frame

  std::span<const double> frame(int k) const {
    return {values.data() + static_cast<std::size_t>(k) * channel_count, static_cast<std::size_t>(channel_count)};
  }
  std::span<double> frame(int k) {
    return {values.data() + static_cast<std::size_t>(k) * channel_count, static_cast<std::size_t>(channel_count)};
  }
};

struct BvhFile {
  Skeleton skeleton;   // skeleton.units filled by detect_unit_frame
  Motion motion;
};

// Throws Error naming the file and line on any malformed input.
BvhFile read_bvh(const std::filesystem::path& path);
BvhFile parse_bvh(std::string_view text, const std::filesystem::path& name_for_errors);

// Writes through a temporary file (no partial output). Values are written with `precision`
// decimal places (fixed notation, as BVH files usually are); the frame time exactly. Joints must
// be in depth-first order (as read_bvh gives them); throws Error otherwise.
void write_bvh(const std::filesystem::path& path, const BvhFile& bvh, int precision = 6);

}  // namespace hypotrack
