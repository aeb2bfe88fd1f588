#include "hypotrack/eval/reproject.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "hypotrack/eval/tracked.hpp"
#include "hypotrack/io/bvh.hpp"
#include "hypotrack/io/calibration.hpp"
#include "hypotrack/keypoints/model_keypoints.hpp"
#include "hypotrack/keypoints/openpose_import.hpp"
#include "hypotrack/track/track_output.hpp"
#include "hypotrack/util/error.hpp"

namespace hypotrack {
namespace {

constexpr std::size_t kHeadTop = 14;              // in humaneva_marker_names() order
constexpr int kLeftAnkle = 15, kRightAnkle = 16;  // COCO-17
constexpr double kMinHeightPx = 8.0;

KeypointErrorStats stats(std::vector<double> v) {
  KeypointErrorStats s;
  s.count = static_cast<int>(v.size());
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  s.median_pct = n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
  s.p90_pct = v[static_cast<std::size_t>(std::ceil(0.9 * static_cast<double>(n))) - 1];   // nearest rank
  return s;
}

double median_of(std::vector<double> v) { return stats(std::move(v)).median_pct; }

}  // namespace

ReprojectReport reproject_keypoints(const std::filesystem::path& track_dir, const std::filesystem::path& keypoints_dir,
                                    const std::filesystem::path& calib, const std::vector<std::string>& selection,
                                    double min_confidence) {
  if (!(min_confidence >= 0.0 && min_confidence <= 1.0))
    throw Error(fmt::format("reproject: min confidence {} is not in [0, 1]", min_confidence));
  const BvhFile motion = read_bvh(track_dir / "motion.bvh");
  const std::vector<int> frames = tracked_frames(track_dir / "frames.jsonl");
  if (static_cast<int>(frames.size()) != motion.motion.frame_count)
    throw Error(fmt::format("{}: {} frames, but frames.jsonl has {} lines", (track_dir / "motion.bvh").string(),
                            motion.motion.frame_count, frames.size()));
  const TrackedSetup setup = tracked_setup(track_dir / "summary.json");
  const BodyModel body = tracked_body(motion.skeleton, setup.body, setup.shape, track_dir / "summary.json");
  const KeypointModel model = default_keypoint_model(motion.skeleton, body, motion.motion.frame(0));

  const std::vector<Camera> all = read_cameras(calib);
  // The selected cameras' places in the calibration: the keypoint folders are its cameras, in order.
  std::vector<std::size_t> views;
  for (const Camera& camera : select_cameras(all, selection, calib))
    views.push_back(static_cast<std::size_t>(
        std::find_if(all.begin(), all.end(), [&](const Camera& c) { return c.name == camera.name; }) - all.begin()));
  const KeypointClip clip = read_keypoints(keypoints_dir, static_cast<int>(all.size()), -1);
  const int clip_end = clip.first_frame + static_cast<int>(clip.views.front().size());
  if (frames.front() >= clip_end || frames.back() < clip.first_frame)
    throw Error(fmt::format("{}: holds frames {} to {}, the track {} to {}: none in common", keypoints_dir.string(),
                            clip.first_frame, clip_end - 1, frames.front(), frames.back()));

  ReprojectReport report;
  report.min_confidence = min_confidence;
  std::vector<std::vector<std::vector<double>>> errors(views.size(), std::vector<std::vector<double>>(kCocoKeypointCount));
  std::vector<int> compared_frames(views.size(), 0);
  std::vector<glm::dmat4> parts(body.parts.size());
  std::array<glm::dvec3, kCocoKeypointCount> world;
  for (std::size_t k = 0; k < frames.size(); ++k) {
    if (clip.find(0, frames[k]) == nullptr) continue;
    const auto frame = motion.motion.frame(static_cast<int>(k));
    body.part_transforms(motion.skeleton, frame, parts);
    model_keypoints(model, parts, world);
    const glm::dvec3 head_top = humaneva_markers(motion.skeleton, body, frame)[kHeadTop];
    for (std::size_t i = 0; i < views.size(); ++i) {
      const Camera& camera = all[views[i]];
      // Image positions in the keypoints' convention: (0, 0) is the top-left pixel's centre.
      const auto image = [&](const glm::dvec3& p) { return camera.project_distorted(p) - glm::dvec2(0.5); };
      bool in_front = camera.to_camera(head_top).z > 0;
      for (const glm::dvec3& p : world) in_front = in_front && camera.to_camera(p).z > 0;
      if (!in_front) continue;
      std::array<glm::dvec2, kCocoKeypointCount> projected;
      for (std::size_t j = 0; j < world.size(); ++j) projected[j] = image(world[j]);
      const double height = std::max(projected[kLeftAnkle].y, projected[kRightAnkle].y) - image(head_top).y;
      if (!(height >= kMinHeightPx)) continue;
      // The detected person nearest the model.
      const KeypointFrame* detected = clip.find(static_cast<int>(views[i]), frames[k]);
      if (detected == nullptr) continue;   // this camera's folder ends sooner
      const KeypointSet* nearest = nullptr;
      double nearest_px = std::numeric_limits<double>::infinity();
      for (const KeypointSet& person : detected->people) {
        std::vector<double> d;
        for (std::size_t j = 0; j < person.size(); ++j)
          if (person[j].confidence >= min_confidence && person[j].confidence > 0)
            d.push_back(glm::length(glm::dvec2(person[j].x, person[j].y) - projected[j]));
        if (!d.empty() && median_of(d) < nearest_px) nearest_px = median_of(d), nearest = &person;
      }
      if (!nearest) continue;
      ++compared_frames[i];
      for (std::size_t j = 0; j < nearest->size(); ++j) {
        const Keypoint2D& kp = (*nearest)[j];
        if (kp.confidence >= min_confidence && kp.confidence > 0)
          errors[i][j].push_back(100.0 * glm::length(glm::dvec2(kp.x, kp.y) - projected[j]) / height);
      }
    }
  }

  std::vector<double> everything;
  for (std::size_t i = 0; i < views.size(); ++i) {
    CameraReprojection c;
    c.name = all[views[i]].name;
    c.view = static_cast<int>(views[i]) + 1;
    c.frames = compared_frames[i];
    std::vector<double> camera_all;
    for (const auto& e : errors[i]) {
      c.keypoints.push_back(stats(e));
      camera_all.insert(camera_all.end(), e.begin(), e.end());
    }
    everything.insert(everything.end(), camera_all.begin(), camera_all.end());
    c.all = stats(std::move(camera_all));
    report.cameras.push_back(std::move(c));
  }
  if (everything.empty())
    throw Error(fmt::format("{}: no keypoint of confidence {} or more in a tracked frame where the model is in view",
                            keypoints_dir.string(), min_confidence));
  report.all = stats(std::move(everything));
  return report;
}

}  // namespace hypotrack
