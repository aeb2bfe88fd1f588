#pragma once
// 2D body keypoints: the 17 COCO keypoints of one person in one image, as a learned detector
// (MoveNet, keypoints/detector.hpp) or another tool (OpenPose, Pose2Sim) gives them, and the
// OpenPose JSON files they are exchanged in (docs/keypoints.md).
#include <array>
#include <filesystem>
#include <span>
#include <string_view>
#include <vector>

namespace hypotrack {

constexpr int kCocoKeypointCount = 17;

// COCO-17 order: nose, left/right eye, left/right ear, left/right shoulder, left/right elbow,
// left/right wrist, left/right hip, left/right knee, left/right ankle ("left_shoulder", ...).
std::span<const std::string_view> coco_keypoint_names();
// Index of a COCO-17 name, or -1.
int coco_keypoint_index(std::string_view name);
// The same keypoint on the other side (left_wrist ↔ right_wrist; the nose is its own mirror).
int coco_mirror(int keypoint);

struct Keypoint2D {
  float x = 0, y = 0;      // input-image pixels, x right, y down, (0, 0) the top-left pixel's centre
  float confidence = 0;    // 0 to 1; 0: not detected
};
using KeypointSet = std::array<Keypoint2D, kCocoKeypointCount>;   // one person, COCO-17 order
// The sum of a person's keypoint confidences: how surely, and how much of them, was seen.
double confidence_sum(const KeypointSet& person);

// Every person one file or one detection found in one image (a detector of one person gives one).
struct KeypointFrame {
  std::vector<KeypointSet> people;
};

// A clip's keypoints: views[view][frame - first_frame], video frames first_frame onwards.
struct KeypointClip {
  std::vector<std::vector<KeypointFrame>> views;
  int first_frame = 0;
  int view_count() const { return static_cast<int>(views.size()); }
  // Video frame `frame` of view `view`, or null when the clip does not hold it.
  const KeypointFrame* find(int view, int frame) const {
    const auto& v = views.at(static_cast<std::size_t>(view));
    const int k = frame - first_frame;
    return k >= 0 && k < static_cast<int>(v.size()) ? &v[static_cast<std::size_t>(k)] : nullptr;
  }
};

// The OpenPose JSON of one image ({"version": 1.3, "people": [{"pose_keypoints_2d": [x, y, c,
// ...]}]}) with the people's keypoints in COCO-17 order, as Pose2Sim reads it. Written atomically.
void write_openpose_json(const std::filesystem::path& file, std::span<const KeypointSet> people);

// DIR/cam<K>/<frame, six digits>_keypoints.json: where `keypoints` writes view K's frame (K from 1).
std::filesystem::path openpose_json_path(const std::filesystem::path& dir, int view, int frame);

}  // namespace hypotrack
