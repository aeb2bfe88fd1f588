#include "hypotrack/model/camera.hpp"

#include <cmath>
#include <fmt/format.h>

#include "hypotrack/util/error.hpp"

namespace hypotrack {

glm::dmat3 Camera::K() const {
  glm::dmat3 k(1.0);  // glm is column-major: k[column][row]
  k[0][0] = fx;
  k[1][1] = fy;
  k[2][0] = cx;
  k[2][1] = cy;
  return k;
}

glm::dvec3 Camera::centre() const { return -(glm::transpose(R) * t); }

glm::dvec2 Camera::project(const glm::dvec3& world) const {
  const glm::dvec3 p = to_camera(world);
  if (orthographic) return {fx * p.x + cx, fy * p.y + cy};
  return {fx * p.x / p.z + cx, fy * p.y / p.z + cy};
}

glm::dvec2 Camera::project_distorted(const glm::dvec3& world) const {
  if (orthographic) return project(world);  // validate() allows no distortion on orthographic cameras
  const glm::dvec3 p = to_camera(world);
  // The Brown–Conrady model exactly as cv::projectPoints evaluates it.
  const double x = p.x / p.z, y = p.y / p.z;
  const auto [k1, k2, p1, p2, k3] = distortion;
  const double r2 = x * x + y * y;
  const double radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
  const double xd = x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x);
  const double yd = y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y;
  return {fx * xd + cx, fy * yd + cy};
}

Ray Camera::camera_ray(double x, double y) const {
  const double nx = (x - cx) / fx, ny = (y - cy) / fy;
  if (orthographic) return {{nx, ny, 0.0}, {0.0, 0.0, 1.0}};
  return {{0.0, 0.0, 0.0}, {nx, ny, 1.0}};
}

Ray Camera::ray(double x, double y) const {
  // R is a rotation, so the world ray keeps the camera ray's parameter t (the depth).
  const Ray c = camera_ray(x, y);
  const glm::dmat3 Rt = glm::transpose(R);
  return {Rt * (c.origin - t), Rt * c.direction};
}

void validate(const Camera& camera, const std::string& where) {
  const std::string who = camera.name.empty() ? std::string("camera") : fmt::format("camera '{}'", camera.name);
  auto fail = [&](const std::string& what) { throw Error(fmt::format("{}: {}: {}", where, who, what)); };
  if (camera.width <= 0 || camera.height <= 0)
    fail(fmt::format("image size {}x{} is not positive", camera.width, camera.height));
  // Pixels and metres: far beyond any camera or room, and small enough that projections stay finite.
  constexpr double kMax = 1e9;
  const auto bounded = [](double v) { return std::abs(v) <= kMax; };   // false for NaN too
  if (!bounded(camera.fx) || !bounded(camera.fy) || camera.fx <= 0.0 || camera.fy <= 0.0)
    fail(fmt::format("focal lengths ({}, {}) must be finite, positive and at most {:g}", camera.fx, camera.fy, kMax));
  if (!bounded(camera.cx) || !bounded(camera.cy))
    fail(fmt::format("principal point ({}, {}) is not finite or beyond ±{:g}", camera.cx, camera.cy, kMax));
  for (double d : camera.distortion)
    if (!bounded(d)) fail(fmt::format("distortion coefficient {} is not finite or beyond ±{:g}", d, kMax));
  if (camera.orthographic)
    for (double d : camera.distortion)
      if (d != 0.0) fail("an orthographic camera takes no lens distortion");
  for (int c = 0; c < 3; ++c)
    for (int r = 0; r < 3; ++r)
      if (!std::isfinite(camera.R[c][r])) fail("rotation is not finite");
  if (!bounded(camera.t.x) || !bounded(camera.t.y) || !bounded(camera.t.z))
    fail(fmt::format("translation is not finite or beyond ±{:g}", kMax));
  // Calibration files store about 16 digits, so orthonormality holds far below this tolerance.
  constexpr double tolerance = 1e-6;
  const glm::dmat3 gram = glm::transpose(camera.R) * camera.R;
  for (int c = 0; c < 3; ++c)
    for (int r = 0; r < 3; ++r)
      if (std::abs(gram[c][r] - (c == r ? 1.0 : 0.0)) > tolerance) fail("rotation is not orthonormal");
  if (glm::determinant(camera.R) < 0.0) fail("rotation is a reflection (determinant -1)");
}

Camera look_at_camera(int width, int height, const glm::dvec3& eye, const glm::dvec3& target,
                      double height_m, double fraction) {
  if (width <= 0 || height <= 0) throw Error(fmt::format("look_at_camera: image size {}x{} is not positive", width, height));
  if (!(height_m > 0.0) || !(fraction > 0.0) || !std::isfinite(height_m) || !std::isfinite(fraction))
    throw Error("look_at_camera: height_m and fraction must be positive");
  const glm::dvec3 view = target - eye;
  const double distance = glm::length(view);
  const glm::dvec3 forward = view / distance;
  const glm::dvec3 up{0.0, 1.0, 0.0};
  const glm::dvec3 side = glm::cross(forward, up);
  if (!(distance > 0.0) || glm::length(side) < 1e-9)
    throw Error("look_at_camera: eye and target must differ and not lie on a vertical line");
  // Camera axes in the world: x right, y down (image rows), z forward; right-handed.
  const glm::dvec3 right = glm::normalize(side);
  const glm::dvec3 down = glm::cross(forward, right);
  Camera camera;
  camera.name = "look_at";
  camera.width = width;
  camera.height = height;
  camera.fy = fraction * height * distance / height_m;
  camera.fx = camera.fy;
  camera.cx = 0.5 * width;
  camera.cy = 0.5 * height;
  camera.R = glm::transpose(glm::dmat3(right, down, forward));  // rows are the camera axes
  camera.t = -(camera.R * eye);
  return camera;
}

}  // namespace hypotrack
