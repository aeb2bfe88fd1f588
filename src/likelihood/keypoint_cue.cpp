#include "hypotrack/likelihood/keypoint_cue.hpp"

#include <opencv2/calib3d.hpp>
#include <vector>

namespace hypotrack {
namespace {

// The limb pairs whose sides a detector may swap: each side's keypoints, left first.
struct SidePair {
  std::array<int, 3> left, right;
  int size;
};
constexpr std::array<SidePair, 3> kSidePairs = {{
    {{1, 3, 0}, {2, 4, 0}, 2},       // eyes and ears
    {{5, 7, 9}, {6, 8, 10}, 3},      // shoulder, elbow, wrist
    {{11, 13, 15}, {12, 14, 16}, 3}  // hip, knee, ankle
}};

// The projection (working pixels, pixel centres at u + 0.5) and its Jacobian d uv / d X.
struct Projected {
  glm::dvec2 uv;
  glm::dmat3x2 jacobian;   // 3 columns (x, y, z) of 2 rows
  bool in_front = false;
};

Projected project_with_jacobian(const Camera& camera, const glm::dvec3& world) {
  Projected p;
  const glm::dvec3 c = camera.to_camera(world);
  if (camera.orthographic) {
    p.uv = {camera.fx * c.x + camera.cx, camera.fy * c.y + camera.cy};
    const glm::dmat3x2 d_cam(camera.fx, 0.0, 0.0, camera.fy, 0.0, 0.0);
    p.jacobian = d_cam * camera.R;
    p.in_front = true;
    return p;
  }
  if (c.z <= 1e-6) return p;
  p.in_front = true;
  const double iz = 1.0 / c.z;
  p.uv = {camera.fx * c.x * iz + camera.cx, camera.fy * c.y * iz + camera.cy};
  // d uv / d camera point, then through R.
  const glm::dmat3x2 d_cam(camera.fx * iz, 0.0, 0.0, camera.fy * iz, -camera.fx * c.x * iz * iz,
                           -camera.fy * c.y * iz * iz);
  p.jacobian = d_cam * camera.R;
  return p;
}

}  // namespace

double keypoint_cost(const ViewKeypoints& detections, const Camera& camera,
                     std::span<const glm::dvec3, kCocoKeypointCount> model, const KeypointCueParams& params,
                     std::span<glm::dvec3> gradient) {
  if (detections.person_height <= 0) return 0.0;
  std::array<Projected, kCocoKeypointCount> projected;
  for (int k = 0; k < kCocoKeypointCount; ++k) projected[k] = project_with_jacobian(camera, model[k]);
  const double inv_h = 1.0 / detections.person_height, s2 = params.sigma * params.sigma;

  // ρ of model keypoint m against detection d, weighted by d's confidence; with `grad`, adds
  // the derivative (scaled by `scale`) to model keypoint m's entry.
  const auto term = [&](int m, int d, double scale, bool grad) {
    const Keypoint2D& det = detections.points[static_cast<std::size_t>(d)];
    if (det.confidence < params.min_confidence) return 0.0;
    const Projected& p = projected[static_cast<std::size_t>(m)];
    if (!p.in_front) return static_cast<double>(det.confidence);   // behind the camera: as far off as can be
    // Detections use pixel-centre indices (keypoints.hpp); the camera puts centres at u + 0.5.
    const glm::dvec2 e = (p.uv - glm::dvec2(det.x + 0.5, det.y + 0.5)) * inv_h;
    const double r2 = glm::dot(e, e), denom = r2 + s2;
    if (grad) {
      // dρ/de = 2 σ² e / (r² + σ²)², de/dX = J / h.
      const glm::dvec2 d_e = (2.0 * s2 / (denom * denom)) * e * inv_h * (scale * det.confidence);
      gradient[static_cast<std::size_t>(m)] += glm::transpose(p.jacobian) * d_e;
    }
    return det.confidence * r2 / denom;
  };

  double weight = 0.0;
  for (const Keypoint2D& d : detections.points)
    if (d.confidence >= params.min_confidence) weight += d.confidence;
  if (weight <= 0.0) return 0.0;
  const bool grad = !gradient.empty();
  const double scale = 1.0 / weight;

  double cost = term(0, 0, scale, grad);   // the nose has no other side
  for (const SidePair& pair : kSidePairs) {
    double straight = 0.0, swapped = 0.0;
    for (int i = 0; i < pair.size; ++i) {
      const int l = pair.left[static_cast<std::size_t>(i)], r = pair.right[static_cast<std::size_t>(i)];
      straight += term(l, l, scale, false) + term(r, r, scale, false);
      swapped += term(l, r, scale, false) + term(r, l, scale, false);
    }
    const bool swap = swapped < straight;
    cost += swap ? swapped : straight;
    if (grad)
      for (int i = 0; i < pair.size; ++i) {
        const int l = pair.left[static_cast<std::size_t>(i)], r = pair.right[static_cast<std::size_t>(i)];
        term(l, swap ? r : l, scale, true);
        term(r, swap ? l : r, scale, true);
      }
  }
  return cost * scale;
}

KeypointSet keypoints_in_working_pixels(const KeypointSet& input, const Camera& calibrated, const Camera& working) {
  // Pixel-centre indices are OpenCV's pixel coordinates, whose principal point is ours − ½.
  std::vector<cv::Point2d> points, ideal;
  for (const Keypoint2D& k : input) points.emplace_back(k.x, k.y);
  const cv::Matx33d K(calibrated.fx, 0, calibrated.cx - 0.5, 0, calibrated.fy, calibrated.cy - 0.5, 0, 0, 1);
  const cv::Matx33d P(working.fx, 0, working.cx - 0.5, 0, working.fy, working.cy - 0.5, 0, 0, 1);
  cv::undistortPoints(points, ideal, K, cv::Mat(calibrated.distortion), cv::noArray(), P);
  KeypointSet out = input;
  for (std::size_t k = 0; k < out.size(); ++k) {
    out[k].x = static_cast<float>(ideal[k].x);
    out[k].y = static_cast<float>(ideal[k].y);
  }
  return out;
}

}  // namespace hypotrack
