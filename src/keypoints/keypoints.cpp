#include "hypotrack/keypoints/keypoints.hpp"

#include <algorithm>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "hypotrack/util/atomic_file.hpp"

namespace hypotrack {
namespace {

constexpr std::array<std::string_view, kCocoKeypointCount> kNames = {
    "nose",       "left_eye",       "right_eye",  "left_ear",    "right_ear",  "left_shoulder",
    "right_shoulder", "left_elbow", "right_elbow", "left_wrist", "right_wrist", "left_hip",
    "right_hip",  "left_knee",      "right_knee", "left_ankle",  "right_ankle"};

}  // namespace

std::span<const std::string_view> coco_keypoint_names() { return kNames; }

int coco_keypoint_index(std::string_view name) {
  const auto it = std::find(kNames.begin(), kNames.end(), name);
  return it == kNames.end() ? -1 : static_cast<int>(it - kNames.begin());
}

double confidence_sum(const KeypointSet& person) {
  double sum = 0.0;
  for (const Keypoint2D& k : person) sum += k.confidence;
  return sum;
}

int coco_mirror(int keypoint) {
  if (keypoint <= 0) return keypoint;
  return keypoint % 2 == 1 ? keypoint + 1 : keypoint - 1;   // left names are odd, right ones even
}

void write_openpose_json(const std::filesystem::path& file, std::span<const KeypointSet> people) {
  nlohmann::json doc = {{"version", 1.3}, {"people", nlohmann::json::array()}};
  for (const KeypointSet& person : people) {
    nlohmann::json values = nlohmann::json::array();
    for (const Keypoint2D& k : person) {
      values.push_back(k.x);
      values.push_back(k.y);
      values.push_back(k.confidence);
    }
    doc["people"].push_back({{"person_id", {-1}}, {"pose_keypoints_2d", std::move(values)}});
  }
  write_file_atomic(file, [&](std::ostream& out) { out << doc.dump() << '\n'; });
}

std::filesystem::path openpose_json_path(const std::filesystem::path& dir, int view, int frame) {
  char name[32];
  std::snprintf(name, sizeof name, "%06d_keypoints.json", frame);
  return dir / ("cam" + std::to_string(view)) / name;
}

}  // namespace hypotrack
