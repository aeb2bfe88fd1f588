// The keypoint cue (likelihood/keypoint_cue.hpp): zero at the detections, bounded, its gradient
// against central differences, left/right swaps absorbed, low confidences ignored, and input
// pixels (with lens distortion) moved into a working camera's.
#include "hypotrack/likelihood/keypoint_cue.hpp"

#include <gtest/gtest.h>

#include <random>

#include "hypotrack/observe/observer.hpp"

namespace hypotrack {
namespace {

Camera test_camera() {
  Camera c = look_at_camera(320, 240, {0.4, 1.2, 4.0}, {0.0, 1.0, 0.0}, 2.0, 0.8);
  c.name = "test";
  return c;
}

// A standing figure's 17 keypoints, facing the camera (+z), its left at +x.
std::array<glm::dvec3, kCocoKeypointCount> figure() {
  std::array<glm::dvec3, kCocoKeypointCount> p;
  p[0] = {0.0, 1.62, 0.1};
  p[1] = {0.03, 1.66, 0.08};
  p[2] = {-0.03, 1.66, 0.08};
  p[3] = {0.075, 1.64, 0.0};
  p[4] = {-0.075, 1.64, 0.0};
  for (int side = 0; side < 2; ++side) {
    const double x = side == 0 ? 1.0 : -1.0;
    p[5 + side] = {0.19 * x, 1.45, 0.0};
    p[7 + side] = {0.24 * x, 1.17, 0.05};
    p[9 + side] = {0.27 * x, 0.92, 0.12};
    p[11 + side] = {0.1 * x, 0.95, 0.0};
    p[13 + side] = {0.11 * x, 0.5, 0.03};
    p[15 + side] = {0.12 * x, 0.08, 0.0};
  }
  return p;
}

// Detections where the camera sees `points` (pixel-centre indices), all with `confidence`.
ViewKeypoints detections_of(const Camera& camera, std::span<const glm::dvec3, kCocoKeypointCount> points,
                            float confidence = 0.9f) {
  ViewKeypoints v;
  for (int k = 0; k < kCocoKeypointCount; ++k) {
    const glm::dvec2 uv = camera.project(points[static_cast<std::size_t>(k)]);
    v.points[static_cast<std::size_t>(k)] = {static_cast<float>(uv.x - 0.5), static_cast<float>(uv.y - 0.5), confidence};
  }
  v.person_height = 150.0;
  return v;
}

TEST(KeypointCue, IsZeroAtTheDetectionsAndBounded) {
  const Camera camera = test_camera();
  const auto points = figure();
  const ViewKeypoints at = detections_of(camera, points);
  EXPECT_NEAR(keypoint_cost(at, camera, points, {}), 0.0, 1e-9);
  auto far = points;
  for (auto& p : far) p += glm::dvec3(5.0, 0.0, 0.0);
  const double cost = keypoint_cost(at, camera, far, {});
  EXPECT_GT(cost, 0.95);
  EXPECT_LT(cost, 1.0);
  // One keypoint far off costs at most its share of the confidence.
  auto one = points;
  one[9] += glm::dvec3(0.0, 3.0, 0.0);
  EXPECT_LT(keypoint_cost(at, camera, one, {}), 1.0 / 17.0 + 1e-9);
  EXPECT_GT(keypoint_cost(at, camera, one, {}), 0.9 / 17.0);
  // No person height (no detections in the view): no cost.
  ViewKeypoints none = at;
  none.person_height = 0;
  EXPECT_EQ(keypoint_cost(none, camera, far, {}), 0.0);
}

TEST(KeypointCue, GradientMatchesCentralDifferences) {
  const Camera camera = test_camera();
  const auto truth = figure();
  ViewKeypoints det = detections_of(camera, truth);
  std::mt19937 rng(7);
  std::normal_distribution<float> noise(0.0f, 4.0f);
  std::uniform_real_distribution<float> conf(0.35f, 1.0f);
  for (auto& d : det.points) {
    d.x += noise(rng);
    d.y += noise(rng);
    d.confidence = conf(rng);
  }
  det.points[3].confidence = 0.1f;   // missing: no gradient from it
  auto model = truth;
  std::normal_distribution<double> shift(0.0, 0.03);
  for (auto& p : model) p += glm::dvec3(shift(rng), shift(rng), shift(rng));
  std::array<glm::dvec3, kCocoKeypointCount> gradient{};
  const KeypointCueParams params;
  keypoint_cost(det, camera, model, params, gradient);
  const double h = 1e-6;
  for (int k = 0; k < kCocoKeypointCount; ++k)
    for (int a = 0; a < 3; ++a) {
      auto plus = model, minus = model;
      plus[static_cast<std::size_t>(k)][a] += h;
      minus[static_cast<std::size_t>(k)][a] -= h;
      const double numeric =
          (keypoint_cost(det, camera, plus, params) - keypoint_cost(det, camera, minus, params)) / (2.0 * h);
      EXPECT_NEAR(gradient[static_cast<std::size_t>(k)][a], numeric, 1e-6 + 1e-4 * std::abs(numeric))
          << "keypoint " << k << " axis " << a;
    }
  EXPECT_EQ(gradient[3], glm::dvec3(0.0));
}

TEST(KeypointCue, ASideSwapOfTheDetectorCostsNothing) {
  const Camera camera = test_camera();
  const auto points = figure();
  ViewKeypoints det = detections_of(camera, points);
  // A back-view detection: every left keypoint labelled right and the other way round.
  ViewKeypoints swapped = det;
  for (int k = 1; k < kCocoKeypointCount; ++k) swapped.points[static_cast<std::size_t>(k)] = det.points[static_cast<std::size_t>(coco_mirror(k))];
  EXPECT_NEAR(keypoint_cost(swapped, camera, points, {}), 0.0, 1e-9);
  // Only the arms swapped: still nothing.
  ViewKeypoints arms = det;
  for (int k : {5, 6, 7, 8, 9, 10}) arms.points[static_cast<std::size_t>(k)] = det.points[static_cast<std::size_t>(coco_mirror(k))];
  EXPECT_NEAR(keypoint_cost(arms, camera, points, {}), 0.0, 1e-9);
  // But a model whose arms cross (left wrist where the right one is) still pays for the wrist
  // against its own arm's elbow and shoulder.
  auto crossed = points;
  std::swap(crossed[9], crossed[10]);
  EXPECT_GT(keypoint_cost(det, camera, crossed, {}), 0.05);
}

TEST(KeypointCue, LowConfidenceDetectionsAreMissing) {
  const Camera camera = test_camera();
  const auto points = figure();
  ViewKeypoints det = detections_of(camera, points);
  det.points[15] = {0.0f, 0.0f, 0.2f};   // below 0.3: a far-off guess that must not count
  EXPECT_NEAR(keypoint_cost(det, camera, points, {}), 0.0, 1e-9);
  KeypointCueParams lower;
  lower.min_confidence = 0.1;
  EXPECT_GT(keypoint_cost(det, camera, points, lower), 0.0);
}

TEST(KeypointCue, InputPixelsMoveIntoTheWorkingCamera) {
  Camera input = test_camera();
  input.width = 640;
  input.height = 480;
  input.fx *= 2;
  input.fy *= 2;
  input.cx *= 2;
  input.cy *= 2;
  input.distortion = {-0.2, 0.05, 0.001, -0.002, 0.0};
  const Camera working = scaled_camera(input, 160, 120);
  Camera ideal = working;
  ideal.distortion = {};
  const auto points = figure();
  KeypointSet detected;
  for (int k = 0; k < kCocoKeypointCount; ++k) {
    const glm::dvec2 uv = input.project_distorted(points[static_cast<std::size_t>(k)]);
    detected[static_cast<std::size_t>(k)] = {static_cast<float>(uv.x - 0.5), static_cast<float>(uv.y - 0.5), 0.8f};
  }
  const KeypointSet moved = keypoints_in_working_pixels(detected, input, ideal);
  for (int k = 0; k < kCocoKeypointCount; ++k) {
    const glm::dvec2 uv = ideal.project(points[static_cast<std::size_t>(k)]);
    EXPECT_NEAR(moved[static_cast<std::size_t>(k)].x, uv.x - 0.5, 0.02) << k;
    EXPECT_NEAR(moved[static_cast<std::size_t>(k)].y, uv.y - 0.5, 0.02) << k;
    EXPECT_EQ(moved[static_cast<std::size_t>(k)].confidence, 0.8f);
  }
}

}  // namespace
}  // namespace hypotrack
