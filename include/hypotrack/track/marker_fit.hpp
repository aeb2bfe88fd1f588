#pragma once
// The pose in a pose space (normally Roberts' 22 DOFs) that best fits given marker positions:
// the accuracy oracle of `eval --oracle`. A tracker that searches only those DOFs, with every
// other channel held at its first frame's value, cannot do better than this fit of the truth.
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

// Starts from `start` (pose.size() values) and returns the parameters minimising the sum of
// squared distances between humaneva_markers of the posed frame and `target` (15, metres),
// within the DOFs' limits.
std::vector<double> fit_pose_to_markers(const Skeleton& skeleton, const BodyModel& body, const PoseSpace& pose,
                                        std::span<const glm::dvec3> target, std::span<const double> start,
                                        const MarkerFitOptions& options = {});

}  // namespace hypotrack
