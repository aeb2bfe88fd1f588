#include "hypotrack/synth/mesh_renderer.hpp"

#include <embree3/rtcore.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "hypotrack/util/error.hpp"

namespace hypotrack {
namespace {

const glm::vec3 kLight1 = glm::normalize(glm::vec3(0.3f, 1.0f, 0.6f));
const glm::vec3 kLight2 = glm::normalize(glm::vec3(-0.6f, 0.2f, -0.8f));
constexpr float kAmbient = 0.35f, kDiffuse1 = 0.55f, kDiffuse2 = 0.25f;

glm::vec3 pattern(const std::string& name, const std::array<glm::vec3, 2>& colours, const glm::vec3& p, float period) {
  const auto cell = [&](float x) { return static_cast<long>(std::floor(x / period)); };
  long parity = 0;
  if (name == "stripes") parity = cell(p.y);
  else if (name == "checks") parity = cell(p.x) + cell(p.y) + cell(p.z);
  return colours[static_cast<std::size_t>(parity & 1)];
}

}  // namespace

struct MeshRenderer::Impl {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  RTCGeometry geometry = nullptr;
  std::vector<glm::uvec3> triangles;
  std::vector<glm::vec3> rest, vertices, normals;
  std::vector<Garment> garment;
  Clothing clothing;
  glm::vec3 lo{0.0f}, hi{0.0f};   // bounds of the posed mesh
};

MeshRenderer::MeshRenderer(std::vector<glm::uvec3> triangles, std::vector<glm::vec3> rest, std::vector<Garment> garment,
                           Clothing clothing)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  if (garment.size() != triangles.size()) throw Error("mesh renderer: one garment per triangle is needed");
  m.triangles = std::move(triangles);
  m.rest = std::move(rest);
  m.garment = std::move(garment);
  m.clothing = std::move(clothing);
  m.device = rtcNewDevice(nullptr);
  if (!m.device) throw Error("mesh renderer: Embree device creation failed");
  m.scene = rtcNewScene(m.device);
  rtcSetSceneBuildQuality(m.scene, RTC_BUILD_QUALITY_LOW);   // rebuilt every frame: build speed first
  rtcSetSceneFlags(m.scene, RTC_SCENE_FLAG_DYNAMIC);
  m.geometry = rtcNewGeometry(m.device, RTC_GEOMETRY_TYPE_TRIANGLE);
  rtcSetGeometryBuildQuality(m.geometry, RTC_BUILD_QUALITY_LOW);
  rtcSetNewGeometryBuffer(m.geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, sizeof(glm::vec3), m.rest.size());
  auto* index = static_cast<glm::uvec3*>(rtcSetNewGeometryBuffer(m.geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                                 sizeof(glm::uvec3), m.triangles.size()));
  std::copy(m.triangles.begin(), m.triangles.end(), index);
  rtcAttachGeometry(m.scene, m.geometry);
  update(m.rest);
}

MeshRenderer::~MeshRenderer() {
  rtcReleaseGeometry(impl_->geometry);
  rtcReleaseScene(impl_->scene);
  rtcReleaseDevice(impl_->device);
}

void MeshRenderer::update(const std::vector<glm::vec3>& vertices) {
  Impl& m = *impl_;
  if (vertices.size() != m.rest.size()) throw Error("mesh renderer: vertex count differs from the mesh's");
  m.vertices = vertices;
  auto* buffer = static_cast<glm::vec3*>(rtcGetGeometryBufferData(m.geometry, RTC_BUFFER_TYPE_VERTEX, 0));
  std::memcpy(buffer, vertices.data(), vertices.size() * sizeof(glm::vec3));
  rtcUpdateGeometryBuffer(m.geometry, RTC_BUFFER_TYPE_VERTEX, 0);
  rtcCommitGeometry(m.geometry);
  rtcCommitScene(m.scene);
  // Area-weighted vertex normals for smooth shading.
  m.normals.assign(vertices.size(), glm::vec3(0.0f));
  m.lo = glm::vec3(std::numeric_limits<float>::max());
  m.hi = -m.lo;
  for (const auto& t : m.triangles) {
    const glm::vec3 n = glm::cross(vertices[t.y] - vertices[t.x], vertices[t.z] - vertices[t.x]);
    for (int k = 0; k < 3; ++k) {
      m.normals[t[k]] += n;
      m.lo = glm::min(m.lo, vertices[t[k]]);
      m.hi = glm::max(m.hi, vertices[t[k]]);
    }
  }
  for (auto& n : m.normals) {
    const float l = glm::length(n);
    n = l > 0 ? n / l : glm::vec3(0, 1, 0);
  }
}

void MeshRenderer::render(const Camera& camera, cv::Mat& bgr, cv::Mat& mask) const {
  const Impl& m = *impl_;
  if (bgr.type() != CV_8UC3 || bgr.cols != camera.width || bgr.rows != camera.height)
    throw Error("mesh renderer: the image must be CV_8UC3 of the camera's size");
  mask.create(camera.height, camera.width, CV_8U);
  mask.setTo(0);
  // Only pixels inside the projected bounding box of the mesh can see it.
  int x0 = 0, y0 = 0, x1 = camera.width, y1 = camera.height;
  bool in_front = true;
  double bx0 = 1e30, by0 = 1e30, bx1 = -1e30, by1 = -1e30;
  for (int c = 0; c < 8 && in_front; ++c) {
    const glm::dvec3 p((c & 1) ? m.hi.x : m.lo.x, (c & 2) ? m.hi.y : m.lo.y, (c & 4) ? m.hi.z : m.lo.z);
    if (!camera.orthographic && camera.to_camera(p).z <= 1e-3) in_front = false;
    const glm::dvec2 q = camera.project(p);
    bx0 = std::min(bx0, q.x), by0 = std::min(by0, q.y), bx1 = std::max(bx1, q.x), by1 = std::max(by1, q.y);
  }
  if (in_front) {
    x0 = std::clamp(static_cast<int>(std::floor(bx0)) - 1, 0, camera.width);
    x1 = std::clamp(static_cast<int>(std::ceil(bx1)) + 1, 0, camera.width);
    y0 = std::clamp(static_cast<int>(std::floor(by0)) - 1, 0, camera.height);
    y1 = std::clamp(static_cast<int>(std::ceil(by1)) + 1, 0, camera.height);
  }
  const float period = static_cast<float>(m.clothing.period_m);
  // Packets of 8 pixels along a row: coherent rays, traced together.
  tbb::parallel_for(y0, y1, [&](int v) {
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
    auto* out = bgr.ptr<cv::Vec3b>(v);
    auto* out_mask = mask.ptr<std::uint8_t>(v);
    for (int u0 = x0; u0 < x1; u0 += 8) {
      alignas(32) int valid[8];
      alignas(32) RTCRayHit8 rh{};
      for (int i = 0; i < 8; ++i) {
        const int u = u0 + i;
        valid[i] = u < x1 ? -1 : 0;
        const Ray ray = camera.ray(u + 0.5, v + 0.5);
        rh.ray.org_x[i] = static_cast<float>(ray.origin.x);
        rh.ray.org_y[i] = static_cast<float>(ray.origin.y);
        rh.ray.org_z[i] = static_cast<float>(ray.origin.z);
        rh.ray.dir_x[i] = static_cast<float>(ray.direction.x);
        rh.ray.dir_y[i] = static_cast<float>(ray.direction.y);
        rh.ray.dir_z[i] = static_cast<float>(ray.direction.z);
        rh.ray.tnear[i] = 0.0f;
        rh.ray.tfar[i] = std::numeric_limits<float>::infinity();
        rh.ray.mask[i] = 0xFFFFFFFFu;
        rh.hit.geomID[i] = RTC_INVALID_GEOMETRY_ID;
      }
      rtcIntersect8(valid, m.scene, &context, &rh);
      for (int i = 0; i < 8; ++i) {
        if (!valid[i] || rh.hit.geomID[i] == RTC_INVALID_GEOMETRY_ID) continue;
        const unsigned prim = rh.hit.primID[i];
        const glm::uvec3 t = m.triangles[prim];
        const float b1 = rh.hit.u[i], b2 = rh.hit.v[i], b0 = 1.0f - b1 - b2;
        glm::vec3 n = glm::normalize(b0 * m.normals[t.x] + b1 * m.normals[t.y] + b2 * m.normals[t.z]);
        const glm::vec3 dir(rh.ray.dir_x[i], rh.ray.dir_y[i], rh.ray.dir_z[i]);
        if (glm::dot(n, dir) > 0) n = -n;   // two-sided: light the side the camera sees
        const glm::vec3 p = b0 * m.rest[t.x] + b1 * m.rest[t.y] + b2 * m.rest[t.z];
        glm::vec3 albedo;
        switch (m.garment[prim]) {
          case Garment::Skin: albedo = m.clothing.skin; break;
          case Garment::Shirt: albedo = pattern(m.clothing.shirt_pattern, m.clothing.shirt, p, period); break;
          case Garment::Trousers: albedo = pattern(m.clothing.trousers_pattern, m.clothing.trousers, p, period); break;
          default: albedo = m.clothing.shoes; break;
        }
        const float light =
            kAmbient + kDiffuse1 * std::max(0.0f, glm::dot(n, kLight1)) + kDiffuse2 * std::max(0.0f, glm::dot(n, kLight2));
        const glm::vec3 c = glm::min(albedo * light, glm::vec3(1.0f)) * 255.0f + 0.5f;
        out[u0 + i] = cv::Vec3b(static_cast<std::uint8_t>(c.b), static_cast<std::uint8_t>(c.g), static_cast<std::uint8_t>(c.r));
        out_mask[u0 + i] = 255;
      }
    }
  });
}

}  // namespace hypotrack
