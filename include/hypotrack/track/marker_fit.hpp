#pragma once
// Poses fitted to points by least squares: the accuracy oracle of `eval --oracle` (a pose space's
// best fit of the true markers: a tracker that searches only those DOFs, with every other channel
// held at its first frame's value, cannot do better), and the inverse kinematics of `init`
// (init/initialise.hpp), which fits keypoints triangulated or seen in the images.
#include <functional>
#include <glm/glm.hpp>
#include <span>
#include <vector>

#include "hypotrack/model/body_model.hpp"
#include "hypotrack/model/pose.hpp"

namespace hypotrack {

struct MarkerFitOptions {
  int iterations = 30;            // Levenberg–Marquardt steps at most
  double difference_step = 1e-3;  // central differences, in DOF units (degrees or file units)
  void validate() const;          // throws Error naming the field
};

// The residuals of one pose (a frame of channel values) into r (residual_count values).
using PoseResiduals = std::function<void(std::span<const double> frame, std::span<double> r)>;

struct PoseFit {
  std::vector<double> params;   // pose.size() values
  double cost = 0.0;            // Σ r² at params
};

// Levenberg–Marquardt from `start` (pose.size() values) over the DOFs listed in `free` (every
// DOF when empty; the others stay at their start), within the DOFs' limits (angles wrapped).
PoseFit fit_pose_least_squares(const PoseSpace& pose, int residual_count, const PoseResiduals& residuals,
                               std::span<const double> start, const MarkerFitOptions& options = {},
                               std::span<const int> free = {});

// The parameters minimising the sum of squared distances between humaneva_markers of the posed
// frame and `target` (15, metres).
std::vector<double> fit_pose_to_markers(const Skeleton& skeleton, const BodyModel& body, const PoseSpace& pose,
                                        std::span<const glm::dvec3> target, std::span<const double> start,
                                        const MarkerFitOptions& options = {});

}  // namespace hypotrack
