#pragma once
// Cameras in the OpenCV convention: x_cam = R·X_world + t, pixel = K·(x/z, y/z, 1).
// Pixel (u, v) covers [u, u+1) × [v, v+1); its centre is (u + 0.5, v + 0.5).
#include <array>
#include <glm/glm.hpp>
#include <string>

namespace hypotrack {

struct Ray {
  glm::dvec3 origin;
  glm::dvec3 direction;   // not normalised: for pixel rays its camera-space z component is 1,
                          // so the ray parameter t of a hit is the camera-space depth
};

struct Camera {
  std::string name;
  int width = 0;
  int height = 0;
  bool orthographic = false;  // orthographic: pixel = (fx·x + cx, fy·y + cy), fx in pixels/metre
  double fx = 1.0, fy = 1.0, cx = 0.0, cy = 0.0;
  std::array<double, 5> distortion{};  // k1 k2 p1 p2 k3 (OpenCV order); rendering ignores it
  glm::dmat3 R{1.0};                    // world → camera rotation
  glm::dvec3 t{0.0};                    // world → camera translation

  glm::dmat3 K() const;                            // intrinsic matrix
  glm::dvec3 to_camera(const glm::dvec3& world) const { return R * world + t; }
  glm::dvec3 centre() const;                       // camera position in the world (perspective)
  // Ideal pixel coordinates (K only, no distortion) of a world point.
  glm::dvec2 project(const glm::dvec3& world) const;
  // With lens distortion, as cv::projectPoints does it.
  glm::dvec2 project_distorted(const glm::dvec3& world) const;
  // The world ray through image position (x, y); the centre of pixel (u, v) is (u+0.5, v+0.5).
  Ray ray(double x, double y) const;
  // The same ray in camera space.
  Ray camera_ray(double x, double y) const;
};

// Checks a camera for use (positive size and focal lengths, finite values, R orthonormal);
// throws Error naming `where` otherwise.
void validate(const Camera& camera, const std::string& where);

// A perspective camera looking at `target` from `eye` with Y up, framing `height_m` metres over
// `fraction` of the image height (used when no calibration is given).
Camera look_at_camera(int width, int height, const glm::dvec3& eye, const glm::dvec3& target,
                      double height_m, double fraction);

}  // namespace hypotrack
