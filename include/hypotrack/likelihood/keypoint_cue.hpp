#pragma once
// The keypoint cue: how far a pose's model keypoints (keypoints/model_keypoints.hpp) project
// from a 2D detector's keypoints in each view. Per view, a confidence-weighted Geman–McClure
// cost of the reprojection errors, each error a fraction of the person's image height:
//   cost = Σ_k c_k ρ(r_k) / Σ_k c_k,  ρ(r) = r² / (r² + σ²),  r_k = |π(X_k) − d_k| / h,
// over the detections with c_k ≥ the confidence threshold; 0 ≤ cost < 1, and a view with no
// detection costs 0. ρ is bounded, so a keypoint the detector put on the wrong limb pulls with
// at most its confidence. Left/right swaps (frequent in back views) are absorbed per limb pair:
// for the arms (shoulder, elbow, wrist), the legs (hip, knee, ankle) and the face's eyes and ears,
// whichever of the two assignments (left to left, or left to right) costs less counts.
// docs/keypoints.md gives the log-likelihood term: −keypoint_weight × cost, summed over views.
#include <array>
#include <glm/glm.hpp>
#include <span>

#include "hypotrack/keypoints/keypoints.hpp"
#include "hypotrack/model/camera.hpp"

namespace hypotrack {

struct KeypointCueParams {
  double sigma = 0.1;             // ρ's scale, as a fraction of the person's height
  double min_confidence = 0.3;    // detections below it are missing
};

// One view's detections in its working camera's pixels (keypoints_in_working_pixels), and the
// person's height there in pixels (> 0).
struct ViewKeypoints {
  KeypointSet points;
  double person_height = 0;
};

// The cost of one view for the 17 model keypoints `model` (world, metres). With `gradient`
// (17 entries), adds d cost / d X_k to each.
double keypoint_cost(const ViewKeypoints& detections, const Camera& camera,
                     std::span<const glm::dvec3, kCocoKeypointCount> model, const KeypointCueParams& params,
                     std::span<glm::dvec3> gradient = {});

// Detections in an input image (the calibrated camera, lens distortion included) moved into a
// working camera's pixels (scaled_camera of it, no distortion), confidences unchanged.
KeypointSet keypoints_in_working_pixels(const KeypointSet& input, const Camera& calibrated, const Camera& working);

}  // namespace hypotrack
