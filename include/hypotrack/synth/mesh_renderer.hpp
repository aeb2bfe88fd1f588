#pragma once
// Ray-cast rendering of the skinned mesh with Embree triangles: Lambertian shading with two
// lights and ambient, procedural clothing evaluated in the mesh's rest coordinates (so patterns
// stay on the body), composited over a background. Pixel (u, v) is sampled at its centre
// (u + 0.5, v + 0.5), as the renderer contract (docs/rendering.md) has it.
#include <array>
#include <cstdint>
#include <glm/glm.hpp>
#include <memory>
#include <opencv2/core/mat.hpp>
#include <string>
#include <vector>

#include "hypotrack/model/camera.hpp"

namespace hypotrack {

// What covers each part of the body.
enum class Garment : std::uint8_t { Skin = 0, Shirt = 1, Trousers = 2, Shoes = 3 };

struct Clothing {
  std::string shirt_pattern = "plain";      // plain, stripes, checks
  std::string trousers_pattern = "plain";   // plain, stripes, checks
  bool short_sleeves = false;
  double period_m = 0.06;                   // stripe / check period in rest-pose metres
  std::array<glm::vec3, 2> shirt{glm::vec3(0.2f, 0.3f, 0.7f), glm::vec3(0.9f, 0.9f, 0.9f)};     // RGB in [0, 1]
  std::array<glm::vec3, 2> trousers{glm::vec3(0.15f, 0.15f, 0.2f), glm::vec3(0.4f, 0.4f, 0.45f)};
  glm::vec3 skin{0.85f, 0.65f, 0.52f};
  glm::vec3 shoes{0.1f, 0.08f, 0.07f};
};

class MeshRenderer {
public:
  // `rest` positions (the fitted rest mesh) carry the clothing pattern; `garment` per triangle.
  MeshRenderer(std::vector<glm::uvec3> triangles, std::vector<glm::vec3> rest, std::vector<Garment> garment,
               Clothing clothing);
  ~MeshRenderer();
  MeshRenderer(const MeshRenderer&) = delete;
  MeshRenderer& operator=(const MeshRenderer&) = delete;

  // New vertex positions (world, metres) for the next renders; rebuilds the acceleration structure.
  void update(const std::vector<glm::vec3>& vertices);

  // Renders into `bgr` (CV_8UC3, camera size), leaving background pixels as they
  // are, and sets `mask` (CV_8U) to 255 where the mesh is seen, 0 elsewhere.
  void render(const Camera& camera, cv::Mat& bgr, cv::Mat& mask) const;

private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace hypotrack
