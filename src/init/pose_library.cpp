#include "hypotrack/init/pose_library.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <fmt/format.h>
#include <glm/gtc/matrix_transform.hpp>
#include <tbb/parallel_for.h>

#include "hypotrack/init/initialise.hpp"
#include "hypotrack/io/bvh.hpp"
#include "hypotrack/track/marker_fit.hpp"
#include "hypotrack/util/error.hpp"
#include "hypotrack/util/paths.hpp"

namespace hypotrack {
namespace {

namespace fs = std::filesystem;
using Markers = std::array<glm::dvec3, 15>;

// The HumanEva markers' left–right pairs (humaneva_marker_names order).
constexpr std::array<std::array<int, 2>, 6> kMirrorPairs{{{1, 2}, {3, 4}, {5, 6}, {7, 8}, {9, 10}, {11, 12}}};
// The stature the library's distances are measured at.
constexpr double kCommonStature = 1.70;

// The turn about +Y that brings the hips' line (right hip to left) onto +X.
double facing_turn(std::span<const glm::dvec3> m) {
  const glm::dvec3 hips = m[1] - m[2];
  return std::atan2(hips.z, hips.x);
}

// The markers relative to the pelvis, turned to face +Z and scaled by `scale`.
Markers canonical(std::span<const glm::dvec3> m, double scale) {
  const glm::dmat3 turn(glm::rotate(glm::dmat4(1.0), facing_turn(m), glm::dvec3(0.0, 1.0, 0.0)));
  Markers out;
  for (std::size_t k = 0; k < out.size(); ++k) out[k] = scale * (turn * (m[k] - m[0]));
  return out;
}

Markers mirror(const Markers& m) {
  Markers out = m;
  for (auto& p : out) p.x = -p.x;
  for (const auto& [a, b] : kMirrorPairs) std::swap(out[static_cast<std::size_t>(a)], out[static_cast<std::size_t>(b)]);
  return out;
}

struct Candidate {
  std::string motion;
  int frame;
  bool mirrored;
  Markers markers;   // canonical, at kCommonStature
};

}  // namespace

void PoseLibraryOptions::validate() const {
  if (frame_step < 1) throw Error(fmt::format("pose library: frame_step {} must be at least 1", frame_step));
  if (!(min_distance_m >= 0.0 && min_distance_m < 1.0))
    throw Error(fmt::format("pose library: min_distance_m {} must be in [0, 1)", min_distance_m));
  if (fit_iterations < 1) throw Error(fmt::format("pose library: fit_iterations {} must be at least 1", fit_iterations));
}

double mean_marker_distance(std::span<const glm::dvec3> a, std::span<const glm::dvec3> b) {
  double sum = 0.0;
  for (std::size_t k = 0; k < a.size(); ++k) sum += glm::length(a[k] - b[k]);
  return sum / static_cast<double>(a.size());
}

std::vector<fs::path> default_pose_motions() {
  const fs::path dir = data_dir() / "mocap";
  std::vector<fs::path> out;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(dir, ec))
    if (entry.path().extension() == ".bvh") out.push_back(entry.path());
  if (out.empty()) throw Error(fmt::format("init: no motions (*.bvh) for the pose library in {}", dir.string()));
  std::sort(out.begin(), out.end());
  return out;
}

void face_forward(const Skeleton& skeleton, const BodyModel& body, int root, std::span<double> frame) {
  const std::vector<glm::dvec3> m = humaneva_markers(skeleton, body, frame);
  const glm::dvec3 pelvis = m[0];
  const glm::dmat4 motion = glm::translate(glm::dmat4(1.0), glm::dvec3(0.0, pelvis.y, 0.0)) *
                            glm::rotate(glm::dmat4(1.0), facing_turn(m), glm::dvec3(0.0, 1.0, 0.0)) *
                            glm::translate(glm::dmat4(1.0), -pelvis);
  move_figure(skeleton, root, motion, frame);
}

std::vector<LibraryPose> build_pose_library(const Skeleton& skeleton, const BodyModel& body, const PoseSpace& space,
                                            std::span<const fs::path> motions, const PoseLibraryOptions& options) {
  options.validate();
  // Every motion's frames, thinned: a pose (and its mirror) joins unless one already in lies closer.
  std::vector<Candidate> kept;
  for (const fs::path& file : motions) {
    const BvhFile bvh = read_bvh(file);
    try {
      const BodyModel source = build_body_model(bvh.skeleton);
      for (int f = 0; f < bvh.motion.frame_count; f += options.frame_step) {
        const auto frame = bvh.motion.frame(f);
        const Markers m = canonical(humaneva_markers(bvh.skeleton, source, frame), kCommonStature / stature_m(bvh.skeleton, source, frame));
        for (const bool mirrored : {false, true}) {
          if (mirrored && !options.mirrored) continue;
          const Markers pose = mirrored ? mirror(m) : m;
          if (std::any_of(kept.begin(), kept.end(), [&](const Candidate& c) { return mean_marker_distance(c.markers, pose) < options.min_distance_m; }))
            continue;
          kept.push_back({file.filename().string(), f, mirrored, pose});
        }
      }
    } catch (const Error& e) {
      throw Error(fmt::format("{}: pose library: {}", file.string(), e.what()));
    }
  }

  // Each retargeted by fitting the skeleton's markers, from its base frame facing +Z.
  std::vector<double> start_frame = space.base;
  face_forward(skeleton, body, root_joint(space, skeleton), start_frame);
  std::vector<double> start(static_cast<std::size_t>(space.size()));
  space.from_frame(start_frame, start);
  const glm::dvec3 pelvis = humaneva_markers(skeleton, body, start_frame)[0];
  const double scale = stature_m(skeleton, body, start_frame) / kCommonStature;
  std::vector<LibraryPose> library(kept.size());
  MarkerFitOptions fit;
  fit.iterations = options.fit_iterations;
  tbb::parallel_for(std::size_t{0}, kept.size(), [&](std::size_t i) {
    std::vector<glm::dvec3> target(kept[i].markers.size());
    for (std::size_t k = 0; k < target.size(); ++k) target[k] = scale * kept[i].markers[k] + glm::dvec3(0.0, pelvis.y, 0.0);
    library[i] = {kept[i].motion, kept[i].frame, kept[i].mirrored, fit_pose_to_markers(skeleton, body, space, target, start, fit)};
  });
  return library;
}

}  // namespace hypotrack
