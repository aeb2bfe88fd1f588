#pragma once
// BVH motion capture: read any hierarchy like the CMU files, write it back.
#include <filesystem>
#include <functional>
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

// The largest magnitude of a BVH number (an OFFSET, a channel value) and of an initial pose's
// channel: 10 km in millimetres, 27,778 turns in degrees; anything beyond is no motion, and its
// squares would overflow forward kinematics and errors.
constexpr double kMaxBvhValue = 1e7;

// Throws Error naming the file and line on any malformed input (a number beyond ±kMaxBvhValue too).
BvhFile read_bvh(const std::filesystem::path& path);
BvhFile parse_bvh(std::string_view text, const std::filesystem::path& name_for_errors);

// Writes through a temporary file (no partial output). Values are written with `precision`
// decimal places (fixed notation, as BVH files usually are); the frame time exactly. Joints must
// be in depth-first order (as read_bvh gives them); throws Error otherwise.
void write_bvh(const std::filesystem::path& path, const BvhFile& bvh, int precision = 6);

// The same for a motion that is not held in memory: `frame_count` frames on `header`'s skeleton
// and frame time (its motion values are not used), frame k's channel values filled in turn by
// next_frame(k, values).
using BvhFrameSource = std::function<void(int k, std::span<double> values)>;
void write_bvh(const std::filesystem::path& path, const BvhFile& header, int frame_count, const BvhFrameSource& next_frame,
               int precision = 6);

// Frames start, start + step, ... up to `last` (inclusive); the frame time is multiplied by step.
// Throws Error naming `name_for_errors` for a range outside the motion or a step below 1.
BvhFile select_frames(const BvhFile& bvh, int start, int last, int step, const std::filesystem::path& name_for_errors);

// Multiplies every length by `factor` (> 0): OFFSETs, End Sites and position channel values.
// skeleton.units.scale is divided by it, so the motion in metres is unchanged.
void scale_lengths(BvhFile& bvh, double factor);

// Re-expresses the file in new axes, new = q · old, for a signed axis permutation q with det +1
// (such as up_axis_rotation gives). OFFSETs, End Sites and positions are permuted; each channel is
// renamed to its new axis, its values negated where the axis flips, so the new file's forward
// kinematics is exactly q · FK · qᵀ. skeleton.units.rotation follows (the metric motion is
// unchanged). Throws std::invalid_argument for any other matrix.
void change_axes(BvhFile& bvh, const glm::dmat3& q);

}  // namespace hypotrack
