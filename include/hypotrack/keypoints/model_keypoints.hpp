#pragma once
// Where the body model's COCO keypoints are: each is a point fixed to one part (an offset in the
// part's frame), since COCO's hips, shoulders and ears are not BVH joint centres. Forward
// kinematics of a pose gives their world positions with no rendering, so the keypoint cue
// scores a whole batch on the host (docs/keypoints.md).
#include <array>
#include <filesystem>
#include <glm/glm.hpp>
#include <span>
#include <vector>
#include <string_view>

#include "hypotrack/keypoints/keypoints.hpp"
#include "hypotrack/model/body_model.hpp"
#include "hypotrack/model/camera.hpp"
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

// World keypoints (metres) as a camera's image sees them: lens distortion included, confidence 1
// (0 behind the camera); where a detector should look for the person.
KeypointSet project_keypoints(const Camera& camera, std::span<const glm::dvec3> points);

// The model refitted to one person from detections at known poses (the tracker's first frame,
// whose pose is given): each keypoint's offset by Gauss–Newton on its reprojection errors over
// the views (and frames) that detect it with confidence ≥ `min_confidence`, with a pull of
// weight `prior` (pixels² per metre²) towards the start's offset, so that what one view cannot
// see (the depth along its ray) stays as it was. A detection farther than `gate` pixels from
// where the start's keypoint (or its mirror, for a side swap) projects is left out; each view's
// side assignment per limb pair is whichever fits the start's projection better.
struct KeypointFitOptions {
  double min_confidence = 0.3;
  double gate = 0.0;        // pixels; 0: no gate
  double prior = 0.0;       // 0: none
  double max_shift = 0.15;  // metres: no offset moves farther from the start's
  int iterations = 10;
};
KeypointModel fit_keypoint_model(const KeypointModel& start, std::span<const std::vector<glm::dmat4>> part_transforms,
                                 std::span<const Camera> cameras, std::span<const std::vector<KeypointSet>> detections,
                                 const KeypointFitOptions& options);

}  // namespace hypotrack
