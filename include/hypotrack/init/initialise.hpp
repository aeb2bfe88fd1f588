#pragma once
// The first pose and the person's skeleton found from 2D keypoints, for `hypotrack init` and for
// `track` without a given first pose (docs/init.md):
//  0. of each view's candidate people (MoveNet's finds in several crops, or a file's people), the
//     one per view that the views agree on (choose_people);
//  1. each COCO keypoint triangulated across the views that see it (RANSAC over view pairs,
//     confidence-weighted DLT on undistorted points, as Pose2Sim does);
//  2. the template skeleton (data/init/template.bvh) scaled to the person: an overall factor
//     from the measured segments (or a given height) and each limb, the hips and the shoulders
//     by their own length within -30/+40 % of it, each measured on this and later frames;
//  3. inverse kinematics: the torso's placement from yaw seeds, then Roberts' 22 DOFs fitted to
//     the 3D points, then to the keypoints' reprojections in every view that agrees with them.
// With one view there is nothing to triangulate: the height (default 1.70 m) gives the scale
// and the fit is to the reprojections alone. The tracker's first frame takes the pose as found:
// searched again with the full likelihood it came out worse (docs/init.md).
#include <array>
#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <span>
#include <vector>

#include "hypotrack/io/bvh.hpp"
#include "hypotrack/keypoints/keypoints.hpp"
#include "hypotrack/model/body_model.hpp"
#include "hypotrack/model/camera.hpp"
#include "hypotrack/track/tracker.hpp"
#include "hypotrack/util/error.hpp"

namespace hypotrack {

struct InitOptions {
  // The person's height in metres (stature_m): 0 measures it from the keypoints (several
  // views) or takes kDefaultHeight (one view); given, it sets the overall scale.
  double height_m = 0.0;
  static constexpr double kDefaultHeight = 1.70;
  float min_confidence = 0.3f;     // keypoints below it are not used
  // RANSAC: a view agrees with a triangulated keypoint when it reprojects within this fraction
  // of the person's height in that image (at least kMinInlierPixels).
  double inlier_fraction = 0.05;
  static constexpr double kMinInlierPixels = 4.0;
  // Without keypoints (init/silhouette_init.hpp): the motions the pose library is drawn from
  // (empty: default_pose_motions(), data/mocap), the yaw seeds per library pose, how many of the
  // best hypotheses the optimiser refines, and its generator's seed.
  std::vector<std::filesystem::path> pose_motions;
  int yaw_seeds = 16;
  int refined = 3;
  std::uint64_t seed = 1;
  void validate() const;           // throws Error naming the field
};

// One keypoint triangulated: its world position (metres) and the views that agree with it.
struct TriangulatedKeypoint {
  bool valid = false;
  glm::dvec3 position{0.0};
  std::vector<int> views;          // 0-based, the inliers the position was solved from
  double error_px = 0.0;           // their mean reprojection error
};
using TriangulatedKeypoints = std::array<TriangulatedKeypoint, kCocoKeypointCount>;

// `keypoints`: one person per camera, in that camera's image pixels. Needs perspective cameras.
TriangulatedKeypoints triangulate_keypoints(std::span<const Camera> cameras, std::span<const KeypointSet> keypoints,
                                            const InitOptions& options);

// Of each view's candidate people (a detector's finds in several crops, or every person of an
// imported file), the one per view that the views agree on: the combination whose triangulated
// keypoints have the most confidence in agreeing views (the sum over keypoints of the agreeing
// views' confidences, triangulate_keypoints). Every combination is scored while there are at
// most kMaxCombinations; beyond, from each of the pairs of views and candidates that score best,
// each other view's best candidate with those, then each view in turn changed while that scores
// better, and the best of those. One view: the tallest candidate in the image of those whose
// torso (a shoulder and a hip) is seen, else the most confident: a clip is mostly of the person
// nearest the camera, and a bystander far off may be detected more confidently. A view without
// candidates gets an empty set (nothing seen); of a view with more than kMaxCandidates, only its
// most confident kMaxCandidates are considered.
inline constexpr std::size_t kMaxCombinations = 4096;
inline constexpr std::size_t kMaxCandidates = 16;
std::vector<KeypointSet> choose_people(std::span<const Camera> cameras, std::span<const std::vector<KeypointSet>> candidates,
                                       const InitOptions& options);

// The template skeleton (data/init/template.bvh, embedded): CMU subject 131's 3dsMax skeleton in
// metres, its one frame a standing pose.
const BvhFile& template_skeleton();

// The template scaled uniformly by `scale` (its frame's root position too), as the keypoint path
// scales it where no segment is measured.
BvhFile scaled_template(double scale);

// The person's height in metres as the body gives it: along the body from the ankles to the
// head top (HumanEva markers): ankle–knee–hip (the mean of both legs), hips' midpoint to the
// neck, neck to the head top, so that it does not depend on the pose.
double stature_m(const Skeleton& skeleton, const BodyModel& body, std::span<const double> frame);

// What initialise_from_keypoints throws when the keypoints do not show enough of the person (a
// frame without them, or with the torso hidden): another frame may.
struct PersonNotSeen : Error {
  using Error::Error;
};

struct InitResult {
  InitialPose pose;                // the skeleton (the template scaled, or the given one) at the found pose
  double height_m = 0.0;           // stature_m of the skeleton
  std::array<glm::dvec3, kCocoKeypointCount> keypoints{};   // the body's at the found pose (world, metres)
  nlohmann::json report;           // init.json's "keypoints" part: points, segments, seeds, residuals
};

// The pose (and, without `skeleton`, the scaled template skeleton) that fits `keypoints` (one per
// camera). `skeleton`: keep its lengths and find only the pose (its first frame is the start).
// `body`: a mapping file for the skeleton (empty: its family's built-in). `sizing_frames`: the
// person's keypoints in later frames (one set per camera each), whose triangulated segments also
// measure the template (each side's length the median over the frames); the pose is this
// frame's. Throws PersonNotSeen when too few keypoints are seen (naming what is missing), Error
// for bad input.
InitResult initialise_from_keypoints(std::span<const Camera> cameras, std::span<const KeypointSet> keypoints,
                                     const InitOptions& options, const BvhFile* skeleton = nullptr,
                                     const std::filesystem::path& body = {},
                                     std::span<const std::vector<KeypointSet>> sizing_frames = {});

}  // namespace hypotrack
