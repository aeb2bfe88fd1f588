#pragma once
// Pose priors that need no image: joint limits (PoseSpace::limit_penalty), the stabiliser
// towards a rest pose (Menezes §2.4) and self-collision between non-adjacent parts, from a
// conservative capsule inside each primitive.
#include <glm/glm.hpp>
#include <span>
#include <utility>
#include <vector>

#include "hypotrack/model/body_model.hpp"

namespace hypotrack {

struct Capsule {
  glm::dvec3 a{0.0}, b{0.0};   // segment ends, world
  double radius = 0.0;
};

// Distance between the closest points of segments [p0, p1] and [q0, q1].
double segment_distance(const glm::dvec3& p0, const glm::dvec3& p1, const glm::dvec3& q0, const glm::dvec3& q1);

class CollisionPrior {
public:
  // Pairs of parts that are not adjacent in the part tree (a part's parent is the part on the
  // nearest ancestor bone) are checked.
  CollisionPrior(const Skeleton& skeleton, const BodyModel& body);
  const std::vector<std::pair<int, int>>& pairs() const { return pairs_; }
  // Capsules inside each part's primitive, from the parts' world transforms
  // (BodyModel::part_transforms): the axis segment inset by the radius, the radius the smallest
  // semi-axis (so a penalty means the primitives do intersect).
  void capsules(std::span<const glm::dmat4> parts, std::vector<Capsule>& out) const;
  // Σ over checked pairs of penetration² (metres²); 0 without collision. `scratch`: the
  // caller's (the scorer's per thread), so that a batch allocates nothing per hypothesis.
  double penalty(std::span<const glm::dmat4> parts, std::vector<Capsule>& scratch) const;
  // The same of a frame (channel values).
  double penalty(std::span<const double> frame) const;

private:
  const Skeleton* skeleton_;
  const BodyModel* body_;
  std::vector<std::pair<int, int>> pairs_;
};

}  // namespace hypotrack
