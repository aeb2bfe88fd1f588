#pragma once
// The search space of the committed 3dsMax walk and analytic batched objectives over it.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <vector>

#include "hypotrack/io/bvh.hpp"
#include "hypotrack/model/body_model.hpp"
#include "hypotrack/model/pose.hpp"
#include "hypotrack/track/optimizer.hpp"
#include "hypotrack/track/search_space.hpp"

namespace hypotrack::track_test {

inline std::filesystem::path walk_file() {
  return std::filesystem::path(HYPOTRACK_DATA_DIR) / "mocap" / "cmu_131_01_start_walk_stop.bvh";
}

struct Walk {
  BvhFile bvh = read_bvh(walk_file());
  BodyModel body = build_body_model(bvh.skeleton);
  PoseSpace pose = roberts22_pose_space(body, bvh.motion.frame(0));
  SearchSpace space = roberts_search_space(pose, bvh.skeleton, body);

  // Frame f of the walk in the 22-DOF space.
  std::vector<double> params(int f) const {
    std::vector<double> x(static_cast<std::size_t>(pose.size()));
    pose.from_frame(bvh.motion.frame(f), x);
    return x;
  }
};

// A mixture of isotropic Gaussian peaks in step-normalised coordinates (u = x / step): the global
// peak at `optimum` (weight 1) and a decoy (weight 0.5). Smooth and broad like Roberts'
// likelihood. Records the size of every batch and whether every hypothesis was inside the limits.
struct PeakObjective {
  const SearchSpace* space = nullptr;
  std::vector<double> optimum, decoy;
  double sigma = 3.0;   // in steps
  mutable std::vector<std::size_t> batch_sizes;
  mutable bool all_inside = true;

  double score(std::span<const double> x) const {
    double a = 0.0, b = 0.0;
    for (std::size_t d = 0; d < x.size(); ++d) {
      const double s = space->step[d];
      a += std::pow((x[d] - optimum[d]) / s, 2);
      b += std::pow((x[d] - decoy[d]) / s, 2);
    }
    return std::log(std::exp(-0.5 * a / (sigma * sigma)) + 0.5 * std::exp(-0.5 * b / (sigma * sigma)) + 1e-300);
  }
  BatchObjective objective() const {
    return [this](std::span<const double> params, std::span<double> out) {
      const auto n = static_cast<std::size_t>(space->dims);
      EXPECT_EQ(params.size(), out.size() * n);
      batch_sizes.push_back(out.size());
      all_inside = all_inside && space->inside(params);
      for (std::size_t i = 0; i < out.size(); ++i) out[i] = score(params.subspan(i * n, n));
    };
  }
};

// Largest |x − y| over DOFs, in steps.
inline double max_error_steps(const SearchSpace& space, std::span<const double> x, std::span<const double> y) {
  double e = 0.0;
  for (std::size_t d = 0; d < x.size(); ++d) e = std::max(e, std::abs(x[d] - y[d]) / space.step[d]);
  return e;
}

// Root mean square of (x − y) over DOFs, in steps.
inline double rms_error_steps(const SearchSpace& space, std::span<const double> x, std::span<const double> y) {
  double e = 0.0;
  for (std::size_t d = 0; d < x.size(); ++d) e += std::pow((x[d] - y[d]) / space.step[d], 2);
  return std::sqrt(e / static_cast<double>(x.size()));
}

}  // namespace hypotrack::track_test
