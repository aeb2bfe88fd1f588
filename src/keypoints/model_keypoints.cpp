#include "hypotrack/keypoints/model_keypoints.hpp"

#include <cmath>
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

KeypointSet project_keypoints(const Camera& camera, std::span<const glm::dvec3> points) {
  KeypointSet out;
  for (std::size_t k = 0; k < out.size() && k < points.size(); ++k) {
    if (!camera.orthographic && camera.to_camera(points[k]).z <= 0.0) continue;
    const glm::dvec2 uv = camera.project_distorted(points[k]);   // pixel centres at u + 0.5
    out[k] = {static_cast<float>(uv.x - 0.5), static_cast<float>(uv.y - 0.5), 1.0f};
  }
  return out;
}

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

namespace {

// The limb groups whose sides a detector may swap (as the keypoint cue takes them).
constexpr std::array<std::array<int, 3>, 3> kLeftGroups = {{{1, 3, -1}, {5, 7, 9}, {11, 13, 15}}};

// For each model keypoint, the detection it is compared with in one view: its own, or its
// mirror's where the group fits the start's projection better swapped.
std::array<int, kCocoKeypointCount> side_assignment(const std::array<glm::dvec2, kCocoKeypointCount>& projected,
                                                    const KeypointSet& detections, double min_confidence) {
  std::array<int, kCocoKeypointCount> assign;
  for (int k = 0; k < kCocoKeypointCount; ++k) assign[static_cast<std::size_t>(k)] = k;
  const auto distance = [&](int model, int detection) {
    const Keypoint2D& d = detections[static_cast<std::size_t>(detection)];
    if (d.confidence < min_confidence) return 0.0;
    return glm::length(projected[static_cast<std::size_t>(model)] - glm::dvec2(d.x, d.y));
  };
  for (const auto& group : kLeftGroups) {
    double straight = 0.0, swapped = 0.0;
    for (const int l : group) {
      if (l < 0) continue;
      const int r = coco_mirror(l);
      straight += distance(l, l) + distance(r, r);
      swapped += distance(l, r) + distance(r, l);
    }
    if (swapped < straight)
      for (const int l : group) {
        if (l < 0) continue;
        assign[static_cast<std::size_t>(l)] = coco_mirror(l);
        assign[static_cast<std::size_t>(coco_mirror(l))] = l;
      }
  }
  return assign;
}

// The image position of `offset` in part transform `t`, as detections give positions (pixel
// centres at integers).
glm::dvec2 image_point(const Camera& camera, const glm::dmat4& t, const glm::dvec3& offset) {
  return camera.project_distorted(glm::dvec3(t * glm::dvec4(offset, 1.0))) - glm::dvec2(0.5);
}

}  // namespace

KeypointModel fit_keypoint_model(const KeypointModel& start, std::span<const std::vector<glm::dmat4>> part_transforms,
                                 std::span<const Camera> cameras, std::span<const std::vector<KeypointSet>> detections,
                                 const KeypointFitOptions& options) {
  if (detections.size() != part_transforms.size())
    throw Error("keypoint fit: detections and poses of different frame counts");
  struct Observation {
    std::size_t frame, view;
    glm::dvec2 at;
    double weight;
  };
  std::vector<std::vector<Observation>> observed(kCocoKeypointCount);
  for (std::size_t f = 0; f < detections.size(); ++f) {
    if (detections[f].size() != cameras.size()) throw Error("keypoint fit: detections for another number of views");
    for (std::size_t v = 0; v < cameras.size(); ++v) {
      std::array<glm::dvec2, kCocoKeypointCount> projected;
      for (int k = 0; k < kCocoKeypointCount; ++k) {
        const ModelKeypoint& p = start.points[static_cast<std::size_t>(k)];
        projected[static_cast<std::size_t>(k)] =
            image_point(cameras[v], part_transforms[f][static_cast<std::size_t>(p.part)], p.offset);
      }
      const auto assign = side_assignment(projected, detections[f][v], options.min_confidence);
      for (int k = 0; k < kCocoKeypointCount; ++k) {
        const Keypoint2D& d = detections[f][v][static_cast<std::size_t>(assign[static_cast<std::size_t>(k)])];
        if (d.confidence < options.min_confidence) continue;
        const glm::dvec2 at(d.x, d.y);
        if (options.gate > 0.0 && glm::length(projected[static_cast<std::size_t>(k)] - at) > options.gate) continue;
        observed[static_cast<std::size_t>(k)].push_back({f, v, at, d.confidence});
      }
    }
  }
  KeypointModel out = start;
  for (int k = 0; k < kCocoKeypointCount; ++k) {
    const auto& obs = observed[static_cast<std::size_t>(k)];
    if (obs.empty()) continue;
    const ModelKeypoint& p = start.points[static_cast<std::size_t>(k)];
    glm::dvec3 offset = p.offset;
    for (int it = 0; it < options.iterations; ++it) {
      // Normal equations of the confidence-weighted residuals and the prior, Jacobian by central
      // differences (three coordinates).
      glm::dmat3 jtj(options.prior);
      glm::dvec3 jtr = options.prior * (offset - p.offset);
      for (const Observation& o : obs) {
        const glm::dmat4& t = part_transforms[o.frame][static_cast<std::size_t>(p.part)];
        const glm::dvec2 r = image_point(cameras[o.view], t, offset) - o.at;
        glm::dmat3x2 j;
        for (int a = 0; a < 3; ++a) {
          glm::dvec3 plus = offset, minus = offset;
          plus[a] += 1e-4;
          minus[a] -= 1e-4;
          j[a] = (image_point(cameras[o.view], t, plus) - image_point(cameras[o.view], t, minus)) / 2e-4;
        }
        jtj += o.weight * (glm::transpose(j) * j);
        jtr += o.weight * (glm::transpose(j) * r);
      }
      if (std::abs(glm::determinant(jtj)) < 1e-12) break;   // one view and no prior: nothing to solve
      const glm::dvec3 step = -(glm::inverse(jtj) * jtr);
      offset += step;
      if (glm::length(step) < 1e-6) break;
    }
    if (const double shift = glm::length(offset - p.offset); shift > options.max_shift)
      offset = p.offset + (options.max_shift / shift) * (offset - p.offset);
    out.points[static_cast<std::size_t>(k)].offset = offset;
  }
  return out;
}

}  // namespace hypotrack
