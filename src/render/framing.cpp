#include "hypotrack/render/framing.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

namespace hypotrack {

Camera front_camera(const Skeleton& skeleton, const BodyModel& body, std::span<const double> frame, int width,
                    int height, double fill, double distance_m, double azimuth_rad) {
  std::vector<glm::dmat4> world(body.parts.size());
  body.part_transforms(skeleton, frame, world);
  // World bounding box over the corners of every part's primitive box.
  glm::dvec3 lo(1e300), hi(-1e300);
  for (std::size_t p = 0; p < body.parts.size(); ++p) {
    const Primitive& prim = body.parts[p].primitive;
    const double grow = prim.kind == PrimitiveKind::Cone ? std::max(1.0, prim.taper) : 1.0;
    for (int c = 0; c < 8; ++c) {
      const glm::dvec3 q((c & 1 ? 1 : -1) * prim.radius0.x * grow, (c & 2 ? 1 : -1) * prim.radius0.y * grow,
                         (c & 4) ? prim.length : 0.0);
      const glm::dvec3 w(world[p] * glm::dvec4(q, 1.0));
      lo = glm::min(lo, w);
      hi = glm::max(hi, w);
    }
  }
  const glm::dvec3 centre = 0.5 * (lo + hi);
  glm::dvec3 forward(0, 0, 1);
  const int left = body.find("left_upper_leg"), right = body.find("right_upper_leg");
  if (left >= 0 && right >= 0) {
    // Facing +z with y up, the body's left is +x: forward = (left − right) × up.
    glm::dvec3 f = glm::cross(glm::dvec3(world[left][3] - world[right][3]), glm::dvec3(0, 1, 0));
    f.y = 0;
    if (glm::length(f) > 1e-6) forward = glm::normalize(f);
  }
  const double c = std::cos(azimuth_rad), s = std::sin(azimuth_rad);
  const glm::dvec3 dir(c * forward.x + s * forward.z, 0.0, -s * forward.x + c * forward.z);
  return look_at_camera(width, height, centre + distance_m * dir, centre, std::max(hi.y - lo.y, 0.1), fill);
}

}  // namespace hypotrack
