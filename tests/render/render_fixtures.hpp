#pragma once
// Scenes for the renderer tests: hand-built bodies seen by hand-built cameras (analytic cases)
// and batches of real, perturbed poses of the sample motion (the verify scene).
#include <cmath>
#include <glm/gtc/matrix_transform.hpp>
#include <string>
#include <vector>

#include "hypotrack/io/bvh.hpp"
#include "hypotrack/model/body_model.hpp"
#include "hypotrack/model/camera.hpp"
#include "hypotrack/render/renderer.hpp"
#include "hypotrack/render/verify.hpp"

namespace hypotrack::test {

// A skeleton of one joint at the origin with three translation channels (metres, Y up).
inline Skeleton one_joint_skeleton() {
  Skeleton s;
  Joint root;
  root.name = "root";
  root.channels = {Channel::Xposition, Channel::Yposition, Channel::Zposition};
  s.joints.push_back(root);
  s.channel_count = 3;
  return s;
}

// A rigid frame with origin `o` whose +z is `z` (and +x as close to `x_hint` as orthogonality allows).
inline glm::dmat4 frame(glm::dvec3 o, glm::dvec3 z, glm::dvec3 x_hint = {1, 0, 0}) {
  z = glm::normalize(z);
  const glm::dvec3 x = glm::normalize(x_hint - glm::dot(x_hint, z) * z);
  const glm::dvec3 y = glm::cross(z, x);
  glm::dmat4 m(1.0);
  m[0] = glm::dvec4(x, 0);
  m[1] = glm::dvec4(y, 0);
  m[2] = glm::dvec4(z, 0);
  m[3] = glm::dvec4(o, 1);
  return m;
}

inline Part make_part(std::string name, PrimitiveKind kind, double a, double b, double taper, double length,
                      const glm::dmat4& offset, int l_div = 4, int t_div = 8) {
  Part p;
  p.name = std::move(name);
  p.bone = 0;
  p.offset = offset;
  p.primitive.kind = kind;
  p.primitive.radius0 = {a, b};
  p.primitive.taper = taper;
  p.primitive.length = length;
  p.grid = {l_div, t_div};
  return p;
}

inline RendererOptions options(const std::string& backend, int threads = 0) {
  RendererOptions o;
  o.backend = backend;
  o.threads = threads;
  return o;
}

// The Vulkan backend with the validation layer on (tests then require zero messages).
inline RendererOptions validated_vulkan() {
  RendererOptions o = options("vulkan");
  o.validation = true;
  return o;
}

// Camera at the world origin looking along +z, image x = world x, image y = world y.
inline Camera pinhole(int w, int h, double f) {
  Camera c;
  c.name = "pinhole";
  c.width = w;
  c.height = h;
  c.fx = c.fy = f;
  c.cx = 0.5 * w;
  c.cy = 0.5 * h;
  return c;
}

inline Camera orthographic(int w, int h, double pixels_per_metre) {
  Camera c = pinhole(w, h, pixels_per_metre);
  c.orthographic = true;
  return c;
}

// A request for one pose (all channels zero) of `body`, geometry only, labels and depth asked for.
struct HandScene {
  Skeleton skeleton = one_joint_skeleton();
  BodyModel body;
  std::vector<double> pose = std::vector<double>(3, 0.0);
  std::vector<Camera> views;

  BatchRequest request() const {
    BatchRequest r;
    r.skeleton = &skeleton;
    r.body = &body;
    r.hypotheses = 1;
    r.poses = pose;
    r.views = views;
    r.outputs.labels = true;
    r.outputs.depth = true;
    return r;
  }
};

// Real poses of the sample walk, perturbed by 10° per rotation channel, in `views` cameras
// around the body, with the verify scene's observations, 20 groups (some regions in none) and
// reference histograms (make_verify_scene); the request asks for no extra outputs.
struct RealBatch : VerifyScene {
  int hypotheses = 0;

  RealBatch(int hyps, int view_count, int width, int height, std::uint64_t seed)
      : VerifyScene(make_verify_scene(options(hyps, view_count, width, height, seed))), hypotheses(hyps) {}

  BatchRequest request() const {
    BatchRequest r = VerifyScene::request(0, hypotheses);
    r.outputs = {};
    return r;
  }

private:
  static VerifyOptions options(int hyps, int view_count, int width, int height, std::uint64_t seed) {
    VerifyOptions o;
    o.bvh = std::string(HYPOTRACK_DATA_DIR) + "/mocap/cmu_131_01_start_walk_stop.bvh";
    o.frame = 650;
    o.batch = hyps;
    o.views = view_count;
    o.width = width;
    o.height = height;
    o.sigma_deg = 10.0;
    o.seed = seed;
    o.groups = 20;
    return o;
  }
};

}  // namespace hypotrack::test
