#include "hypotrack/likelihood/priors.hpp"

#include <algorithm>
#include <cmath>

namespace hypotrack {

double segment_distance(const glm::dvec3& p0, const glm::dvec3& p1, const glm::dvec3& q0, const glm::dvec3& q1) {
  // Closest points of two segments (Ericson, Real-Time Collision Detection §5.1.9).
  const glm::dvec3 d1 = p1 - p0, d2 = q1 - q0, r = p0 - q0;
  const double a = glm::dot(d1, d1), e = glm::dot(d2, d2), f = glm::dot(d2, r);
  constexpr double kEps = 1e-12;
  double s = 0.0, t = 0.0;
  if (a <= kEps && e <= kEps) return glm::length(r);
  if (a <= kEps) {
    t = std::clamp(f / e, 0.0, 1.0);
  } else {
    const double c = glm::dot(d1, r);
    if (e <= kEps) {
      s = std::clamp(-c / a, 0.0, 1.0);
    } else {
      const double b = glm::dot(d1, d2), denom = a * e - b * b;
      s = denom > kEps ? std::clamp((b * f - c * e) / denom, 0.0, 1.0) : 0.0;
      t = (b * s + f) / e;
      if (t < 0.0) {
        t = 0.0;
        s = std::clamp(-c / a, 0.0, 1.0);
      } else if (t > 1.0) {
        t = 1.0;
        s = std::clamp((b - c) / a, 0.0, 1.0);
      }
    }
  }
  return glm::length((p0 + d1 * s) - (q0 + d2 * t));
}

CollisionPrior::CollisionPrior(const Skeleton& skeleton, const BodyModel& body) : skeleton_(&skeleton), body_(&body) {
  const int parts = static_cast<int>(body.parts.size());
  // The part tree: a part's parent is the part carried by its nearest ancestor bone (parts on
  // one bone are siblings of each other's parent, so they count as adjacent too).
  std::vector<int> part_on_bone(skeleton.joints.size(), -1);
  for (int p = 0; p < parts; ++p)
    if (part_on_bone[body.parts[p].bone] < 0) part_on_bone[body.parts[p].bone] = p;
  std::vector<int> parent(parts, -1);
  for (int p = 0; p < parts; ++p) {
    const int first = part_on_bone[body.parts[p].bone];
    if (first != p) {
      parent[p] = first;
      continue;
    }
    for (int j = skeleton.joints[body.parts[p].bone].parent; j >= 0; j = skeleton.joints[j].parent)
      if (part_on_bone[j] >= 0) {
        parent[p] = part_on_bone[j];
        break;
      }
  }
  for (int a = 0; a < parts; ++a)
    for (int b = a + 1; b < parts; ++b) {
      const bool adjacent = parent[a] == b || parent[b] == a || (parent[a] >= 0 && parent[a] == parent[b] &&
                                                                 body.parts[a].bone == body.parts[b].bone);
      if (!adjacent) pairs_.emplace_back(a, b);
    }
}

void CollisionPrior::capsules(std::span<const glm::dmat4> parts, std::vector<Capsule>& out) const {
  out.resize(body_->parts.size());
  for (std::size_t p = 0; p < body_->parts.size(); ++p) {
    const Primitive& prim = body_->parts[p].primitive;
    double radius = std::min(prim.radius0.x, prim.radius0.y);
    if (prim.kind == PrimitiveKind::Cone) radius *= std::min(1.0, prim.taper);
    // Inset the axis by the radius so the capsule's round ends stay inside the caps.
    radius = std::min(radius, 0.5 * prim.length);
    const double z0 = radius, z1 = prim.length - radius;
    const glm::dmat4& m = parts[p];
    out[p].a = glm::dvec3(m * glm::dvec4(0.0, 0.0, z0, 1.0));
    out[p].b = glm::dvec3(m * glm::dvec4(0.0, 0.0, z1, 1.0));
    out[p].radius = radius;
  }
}

double CollisionPrior::penalty(std::span<const glm::dmat4> parts, std::vector<Capsule>& scratch) const {
  capsules(parts, scratch);
  double sum = 0.0;
  for (const auto& [a, b] : pairs_) {
    const Capsule& ca = scratch[a];
    const Capsule& cb = scratch[b];
    const double depth = ca.radius + cb.radius - segment_distance(ca.a, ca.b, cb.a, cb.b);
    if (depth > 0.0) sum += depth * depth;
  }
  return sum;
}

double CollisionPrior::penalty(std::span<const double> frame) const {
  std::vector<glm::dmat4> parts(body_->parts.size());
  body_->part_transforms(*skeleton_, frame, parts);
  std::vector<Capsule> scratch;
  return penalty(parts, scratch);
}

}  // namespace hypotrack
