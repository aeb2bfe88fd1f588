#pragma once
// Where the body model's COCO keypoints are: each is a point fixed to one part (an offset in the
// part's frame), since COCO's hips, shoulders and ears are not BVH joint centres. Forward
// kinematics of a pose gives their world positions with no rendering, so the keypoint cue
// scores a whole batch on the host (docs/keypoints.md).
#include <array>
#include <filesystem>
#include <glm/glm.hpp>
#include <span>
#include <string_view>

#include "hypotrack/keypoints/keypoints.hpp"
#include "hypotrack/model/body_model.hpp"
#include "hypotrack/model/skeleton.hpp"

namespace hypotrack {

struct ModelKeypoint {
  int part = -1;              // index into BodyModel::parts
  glm::dvec3 offset{0.0};     // in the part's frame, metres
};

struct KeypointModel {
  std::array<ModelKeypoint, kCocoKeypointCount> points;   // COCO-17 order
};

// The default keypoints of a body with the 15 standard parts, placed at the rest pose `frame`:
// shoulders, elbows, wrists, hips, knees and ankles at their parts' joints (shifted by the
// documented offsets), the nose, eyes and ears on the head in front of and beside its centre,
// with "front" and "left" taken from the shoulders at that pose. Throws Error naming a missing part.
KeypointModel default_keypoint_model(const Skeleton& skeleton, const BodyModel& body, std::span<const double> frame);

// World positions (metres, Y up) of the 17 keypoints from the parts' world transforms
// (BodyModel::part_transforms of one pose).
void model_keypoints(const KeypointModel& model, std::span<const glm::dmat4> part_transforms,
                     std::span<glm::dvec3> out);
std::array<glm::dvec3, kCocoKeypointCount> model_keypoints(const Skeleton& skeleton, const BodyModel& body,
                                                           const KeypointModel& model, std::span<const double> frame);

}  // namespace hypotrack
