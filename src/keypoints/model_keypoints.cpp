#include "hypotrack/keypoints/model_keypoints.hpp"

#include <vector>

#include "hypotrack/util/error.hpp"

namespace hypotrack {
namespace {

int need_part(const BodyModel& body, std::string_view name) {
  const int p = body.find(name);
  if (p < 0) throw Error("body model '" + body.family + "' has no " + std::string(name) + " part for the keypoints");
  return p;
}

glm::dvec3 to_part(const glm::dmat4& part, const glm::dvec3& world) {
  return glm::dvec3(glm::inverse(part) * glm::dvec4(world, 1.0));
}

glm::dvec3 origin(const glm::dmat4& t) { return glm::dvec3(t[3]); }
glm::dvec3 along(const glm::dmat4& t, double z) { return glm::dvec3(t * glm::dvec4(0.0, 0.0, z, 1.0)); }

}  // namespace

KeypointModel default_keypoint_model(const Skeleton& skeleton, const BodyModel& body, std::span<const double> frame) {
  std::vector<glm::dmat4> parts(body.parts.size());
  body.part_transforms(skeleton, frame, parts);
  KeypointModel model;
  // A keypoint at a world point of the rest pose, fixed to `part` from then on.
  const auto fix = [&](int keypoint, int part, const glm::dvec3& world) {
    model.points[static_cast<std::size_t>(keypoint)] = {part, to_part(parts[static_cast<std::size_t>(part)], world)};
  };
  const auto at = [&](std::string_view name) -> const glm::dmat4& {
    return parts[static_cast<std::size_t>(need_part(body, name))];
  };
  const auto length = [&](std::string_view name) {
    return body.parts[static_cast<std::size_t>(need_part(body, name))].primitive.length;
  };

  // Limb keypoints at the joints that start (or, wrists and ankles, end) their limb parts: COCO
  // annotates the visible joint centre, which is where MoveNet puts them too.
  for (const std::string_view side : {"left", "right"}) {
    const std::string s(side);
    const int k = s == "left" ? 0 : 1;
    fix(5 + k, need_part(body, s + "_upper_arm"), origin(at(s + "_upper_arm")));
    fix(7 + k, need_part(body, s + "_lower_arm"), origin(at(s + "_lower_arm")));
    fix(9 + k, need_part(body, s + "_lower_arm"), along(at(s + "_lower_arm"), length(s + "_lower_arm")));
    fix(11 + k, need_part(body, s + "_upper_leg"), origin(at(s + "_upper_leg")));
    fix(13 + k, need_part(body, s + "_lower_leg"), origin(at(s + "_lower_leg")));
    fix(15 + k, need_part(body, s + "_lower_leg"), along(at(s + "_lower_leg"), length(s + "_lower_leg")));
  }

  // The face on the head, from the head's centre along the body's front and left at this pose:
  // left from the right shoulder to the left one, up along the head, front = left × up.
  const int head = need_part(body, "head");
  const glm::dmat4& h = parts[static_cast<std::size_t>(head)];
  const double head_length = body.parts[static_cast<std::size_t>(head)].primitive.length;
  const glm::dvec3 centre = along(h, 0.5 * head_length);
  const glm::dvec3 up = glm::normalize(along(h, head_length) - origin(h));
  glm::dvec3 left = origin(at("left_upper_arm")) - origin(at("right_upper_arm"));
  left = glm::normalize(left - glm::dot(left, up) * up);
  const glm::dvec3 front = glm::cross(left, up);
  // Offsets from an adult head (about 0.23 m from chin to crown): the nose 0.10 m in front of the
  // centre and 0.02 m below it, the eyes 0.08 m in front and 0.032 m to each side, the ears 0.075 m
  // to each side.
  fix(0, head, centre + 0.10 * front - 0.02 * up);
  fix(1, head, centre + 0.08 * front + 0.032 * left + 0.01 * up);
  fix(2, head, centre + 0.08 * front - 0.032 * left + 0.01 * up);
  fix(3, head, centre + 0.075 * left);
  fix(4, head, centre - 0.075 * left);
  return model;
}

void model_keypoints(const KeypointModel& model, std::span<const glm::dmat4> part_transforms,
                     std::span<glm::dvec3> out) {
  for (std::size_t k = 0; k < model.points.size(); ++k) {
    const ModelKeypoint& p = model.points[k];
    out[k] = glm::dvec3(part_transforms[static_cast<std::size_t>(p.part)] * glm::dvec4(p.offset, 1.0));
  }
}

std::array<glm::dvec3, kCocoKeypointCount> model_keypoints(const Skeleton& skeleton, const BodyModel& body,
                                                           const KeypointModel& model, std::span<const double> frame) {
  std::vector<glm::dmat4> parts(body.parts.size());
  body.part_transforms(skeleton, frame, parts);
  std::array<glm::dvec3, kCocoKeypointCount> out;
  model_keypoints(model, parts, out);
  return out;
}

}  // namespace hypotrack
