#include "hypotrack/model/camera.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <opencv2/calib3d.hpp>
#include <random>
#include <vector>

#include "hypotrack/util/error.hpp"

namespace hypotrack {
namespace {

// A camera at a random place looking roughly at the origin, with random intrinsics.
Camera random_camera(std::mt19937& rng, bool distorted) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const glm::dvec3 eye{3.0 * u(rng), 1.5 + 0.5 * u(rng), 4.0 + u(rng)};
  Camera c = look_at_camera(640, 480, eye, {0.2 * u(rng), 0.9, 0.2 * u(rng)}, 2.0, 0.8);
  c.name = "random";
  c.fx *= 1.0 + 0.05 * u(rng);
  c.cx += 20.0 * u(rng);
  c.cy += 20.0 * u(rng);
  if (distorted) c.distortion = {0.1 * u(rng), 0.05 * u(rng), 0.002 * u(rng), 0.002 * u(rng), 0.01 * u(rng)};
  return c;
}

std::vector<glm::dvec3> random_points(std::mt19937& rng, int n) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<glm::dvec3> points;
  for (int i = 0; i < n; ++i) points.push_back({0.8 * u(rng), 0.9 + 0.9 * u(rng), 0.8 * u(rng)});
  return points;
}

// cv::projectPoints with exactly the camera's parameters: the independent reference.
std::vector<cv::Point2d> opencv_project(const Camera& c, const std::vector<glm::dvec3>& points) {
  cv::Matx33d r;
  for (int row = 0; row < 3; ++row)
    for (int col = 0; col < 3; ++col) r(row, col) = c.R[col][row];
  cv::Vec3d rvec;
  cv::Rodrigues(r, rvec);
  const cv::Vec3d tvec(c.t.x, c.t.y, c.t.z);
  const cv::Matx33d k(c.fx, 0, c.cx, 0, c.fy, c.cy, 0, 0, 1);
  const cv::Matx<double, 1, 5> d(c.distortion[0], c.distortion[1], c.distortion[2], c.distortion[3], c.distortion[4]);
  std::vector<cv::Point3d> object;
  for (const auto& p : points) object.emplace_back(p.x, p.y, p.z);
  std::vector<cv::Point2d> image;
  cv::projectPoints(object, rvec, tvec, k, d, image);
  return image;
}

TEST(Camera, ProjectionMatchesOpenCvProjectPoints) {
  std::mt19937 rng(7);
  for (bool distorted : {false, true}) {
    for (int trial = 0; trial < 20; ++trial) {
      const Camera c = random_camera(rng, distorted);
      const auto points = random_points(rng, 50);
      const auto reference = opencv_project(c, points);
      for (std::size_t i = 0; i < points.size(); ++i) {
        const glm::dvec2 p = c.project_distorted(points[i]);
        EXPECT_NEAR(p.x, reference[i].x, 1e-6);
        EXPECT_NEAR(p.y, reference[i].y, 1e-6);
        if (!distorted) {
          const glm::dvec2 ideal = c.project(points[i]);
          EXPECT_NEAR(ideal.x, reference[i].x, 1e-6);
          EXPECT_NEAR(ideal.y, reference[i].y, 1e-6);
        }
      }
    }
  }
}

TEST(Camera, DistortionMovesPointsButProjectIgnoresIt) {
  std::mt19937 rng(11);
  Camera c = random_camera(rng, false);
  c.distortion = {-0.2, 0.0, 0.0, 0.0, 0.0};
  const glm::dvec3 corner = c.ray(5.0, 5.0).origin + 3.0 * c.ray(5.0, 5.0).direction;
  EXPECT_NEAR(glm::length(c.project(corner) - glm::dvec2(5.0, 5.0)), 0.0, 1e-9);
  EXPECT_GT(glm::length(c.project_distorted(corner) - c.project(corner)), 1.0);
}

TEST(Camera, RayThroughProjectionPassesThroughThePoint) {
  std::mt19937 rng(3);
  for (bool orthographic : {false, true}) {
    Camera c = random_camera(rng, false);
    if (orthographic) {
      c.orthographic = true;
      c.fx = c.fy = 200.0;  // pixels per metre
    }
    for (const auto& x : random_points(rng, 100)) {
      const glm::dvec2 p = c.project(x);
      const Ray r = c.ray(p.x, p.y);
      const double depth = c.to_camera(x).z;
      EXPECT_LT(glm::length(r.origin + depth * r.direction - x), 1e-9);
      const Ray rc = c.camera_ray(p.x, p.y);
      EXPECT_DOUBLE_EQ(rc.direction.z, 1.0);
      EXPECT_LT(glm::length(rc.origin + depth * rc.direction - c.to_camera(x)), 1e-9);
    }
  }
}

TEST(Camera, PixelCentresAndCentre) {
  Camera c;
  c.width = 4;
  c.height = 2;
  c.fx = c.fy = 10.0;
  c.cx = 2.0;
  c.cy = 1.0;
  c.t = {0.5, -1.0, 2.0};
  // The principal point (2, 1) is the corner shared by pixels (1, 0) and (2, 1): the centre of
  // pixel (1, 0) is half a pixel to the left of it and above.
  const Ray r = c.camera_ray(1 + 0.5, 0 + 0.5);
  EXPECT_DOUBLE_EQ(r.direction.x, -0.05);
  EXPECT_DOUBLE_EQ(r.direction.y, -0.05);
  EXPECT_EQ(r.origin, glm::dvec3(0.0));
  EXPECT_LT(glm::length(c.to_camera(c.centre())), 1e-12);
  EXPECT_LT(glm::length(c.ray(3.3, 0.7).origin - c.centre()), 1e-12);
  EXPECT_EQ(c.K()[2][0], 2.0);  // glm column 2, row 0
  EXPECT_EQ(c.K()[2][1], 1.0);
  EXPECT_EQ(c.K()[2][2], 1.0);
}

TEST(Camera, OrthographicProjectionAndRays) {
  Camera c;
  c.width = 200;
  c.height = 100;
  c.orthographic = true;
  c.fx = c.fy = 50.0;  // pixels per metre
  c.cx = 100.0;
  c.cy = 50.0;
  c.t = {0.0, 0.0, 5.0};
  const glm::dvec3 x{0.4, -0.2, 1.0};
  EXPECT_EQ(c.project(x), glm::dvec2(120.0, 40.0));
  EXPECT_EQ(c.project(x + glm::dvec3(0, 0, 3)), c.project(x));  // depth does not matter
  const Ray r = c.camera_ray(120.0, 40.0);
  EXPECT_EQ(r.origin, glm::dvec3(0.4, -0.2, 0.0));
  EXPECT_EQ(r.direction, glm::dvec3(0.0, 0.0, 1.0));
  EXPECT_EQ(c.ray(120.0, 40.0).origin, glm::dvec3(0.4, -0.2, -5.0));
}

TEST(Camera, LookAtFramesTheRequestedHeight) {
  const glm::dvec3 target{0.0, 1.0, 0.0};
  const Camera c = look_at_camera(320, 240, {0.0, 1.0, 5.0}, target, 2.0, 0.8);
  EXPECT_NO_THROW(validate(c, "look_at"));
  EXPECT_NEAR(glm::length(c.project(target) - glm::dvec2(160.0, 120.0)), 0.0, 1e-9);
  const glm::dvec2 top = c.project(target + glm::dvec3(0, 1, 0));
  const glm::dvec2 bottom = c.project(target - glm::dvec3(0, 1, 0));
  EXPECT_NEAR(bottom.y - top.y, 0.8 * 240, 1e-9);                        // 2 m over 80% of the height
  EXPECT_GT(c.project(target + glm::dvec3(0.5, 0, 0)).x, 160.0);        // +X is to the right seen from +Z
  EXPECT_NEAR(glm::length(c.centre() - glm::dvec3(0.0, 1.0, 5.0)), 0.0, 1e-12);
  EXPECT_THROW(look_at_camera(320, 240, {0, 5, 0}, {0, 1, 0}, 2.0, 0.8), Error);  // straight down
  EXPECT_THROW(look_at_camera(320, 240, target, target, 2.0, 0.8), Error);
  EXPECT_THROW(look_at_camera(0, 240, {0, 1, 5}, target, 2.0, 0.8), Error);
}

void expect_invalid(const Camera& c, const std::string& needle) {
  try {
    validate(c, "cams.yaml");
    ADD_FAILURE() << "validate accepted a camera with: " << needle;
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("cams.yaml: camera 'bad'"), std::string::npos) << what;
    EXPECT_NE(what.find(needle), std::string::npos) << what;
  }
}

TEST(Camera, ValidateRejectsBadCameras) {
  Camera good = look_at_camera(64, 48, {0, 1, 3}, {0, 1, 0}, 2.0, 0.8);
  good.name = "bad";
  EXPECT_NO_THROW(validate(good, "cams.yaml"));
  Camera c = good;
  c.width = 0;
  expect_invalid(c, "image size");
  c = good;
  c.fy = -1.0;
  expect_invalid(c, "focal lengths");
  c = good;
  c.cx = std::numeric_limits<double>::quiet_NaN();
  expect_invalid(c, "principal point");
  c = good;
  c.distortion[1] = std::numeric_limits<double>::infinity();
  expect_invalid(c, "distortion");
  c = good;
  c.R[0][0] *= 1.01;
  expect_invalid(c, "orthonormal");
  c = good;
  c.R[0] = -c.R[0];
  expect_invalid(c, "reflection");
  c = good;
  c.t.z = std::numeric_limits<double>::quiet_NaN();
  expect_invalid(c, "translation");
  c = good;
  c.orthographic = true;
  c.distortion[0] = 0.1;
  expect_invalid(c, "orthographic");
}

}  // namespace
}  // namespace hypotrack
