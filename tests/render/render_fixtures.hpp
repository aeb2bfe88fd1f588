#pragma once
// Scenes for the renderer tests: hand-built bodies seen by hand-built cameras (analytic cases)
// and batches of real, perturbed poses of the sample motion with synthetic observations.
#include <cmath>
#include <glm/gtc/matrix_transform.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <string>
#include <vector>

#include "hypotrack/io/bvh.hpp"
#include "hypotrack/model/body_model.hpp"
#include "hypotrack/model/camera.hpp"
#include "hypotrack/observe/colour_bins.hpp"
#include "hypotrack/render/renderer.hpp"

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

// Real poses of the sample walk, perturbed by a few degrees per channel, in `views` cameras
// around the body, with observations made from the sample frame and seeded noise.
struct RealBatch {
  BvhFile bvh;
  BodyModel body;
  std::vector<double> poses;
  std::vector<Camera> views;
  std::vector<std::vector<std::uint16_t>> bins;
  std::vector<std::vector<std::uint8_t>> foreground, edges;
  std::vector<ViewObservation> observations;
  RegionGroups groups;
  std::vector<float> reference;
  int hypotheses = 0;

  RealBatch(int hyps, int view_count, int width, int height, std::uint32_t seed) : hypotheses(hyps) {
    bvh = read_bvh(std::string(HYPOTRACK_DATA_DIR) + "/mocap/cmu_131_01_start_walk_stop.bvh");
    body = build_body_model(bvh.skeleton);
    std::mt19937 rng(seed);
    std::normal_distribution<double> degrees(0.0, 4.0);
    const Skeleton& sk = bvh.skeleton;
    const int frames = bvh.motion.frame_count;
    for (int h = 0; h < hyps; ++h) {
      const auto f = bvh.motion.frame((h * 37) % frames);
      for (const Joint& j : sk.joints)
        for (std::size_t c = 0; c < j.channels.size(); ++c)
          poses.push_back(f[j.first_channel + c] + (is_rotation(j.channels[c]) ? degrees(rng) : 0.0));
    }
    // Frame every camera on the first pose's root, from around the body.
    std::vector<glm::dmat4> world(sk.joints.size());
    forward_kinematics_metric(sk, std::span<const double>(poses.data(), sk.channel_count), world);
    const glm::dvec3 root(world[0][3]);
    for (int v = 0; v < view_count; ++v) {
      const double a = 2 * 3.14159265358979 * v / view_count + 0.3;
      const glm::dvec3 eye = root + glm::dvec3(4.0 * std::sin(a), 0.3, 4.0 * std::cos(a));
      views.push_back(look_at_camera(width, height, eye, root, 2.2, 0.8));
    }
    cv::Mat image = cv::imread(std::string(HYPOTRACK_DATA_DIR) + "/frames/pose2sim_cam01_f030.jpg");
    cv::resize(image, image, cv::Size(width, height), 0, 0, cv::INTER_AREA);
    std::uniform_int_distribution<int> byte(0, 255);
    for (int v = 0; v < view_count; ++v) {
      bins.push_back(colour_bin_image(image));
      std::vector<std::uint8_t> fg(static_cast<std::size_t>(width) * height), ed(fg.size());
      for (auto& x : fg) x = static_cast<std::uint8_t>(byte(rng));
      for (auto& x : ed) x = static_cast<std::uint8_t>(byte(rng));
      foreground.push_back(std::move(fg));
      edges.push_back(std::move(ed));
    }
    for (int v = 0; v < view_count; ++v) observations.push_back({width, height, bins[v], foreground[v], edges[v]});
    // An arbitrary grouping: 20 groups over the atomic regions, every 11th region in none.
    groups.group_count = 20;
    groups.group_of.resize(static_cast<std::size_t>(body.atomic_region_count()));
    for (std::size_t r = 0; r < groups.group_of.size(); ++r)
      groups.group_of[r] = r % 11 == 10 ? kNoGroup : static_cast<std::uint16_t>((r * 7 / 5) % 20);
    std::uniform_real_distribution<float> unit(0.0f, 1.0f);
    reference.resize(static_cast<std::size_t>(groups.group_count) * kColourBins);
    for (int g = 0; g < groups.group_count; ++g) {
      double sum = 0;
      for (int b = 0; b < kColourBins; ++b) sum += reference[g * kColourBins + b] = unit(rng) < 0.3f ? unit(rng) : 0.0f;
      for (int b = 0; b < kColourBins; ++b) reference[g * kColourBins + b] = static_cast<float>(reference[g * kColourBins + b] / sum);
    }
  }

  BatchRequest request() const {
    BatchRequest r;
    r.skeleton = &bvh.skeleton;
    r.body = &body;
    r.hypotheses = hypotheses;
    r.poses = poses;
    r.views = views;
    r.observations = observations;
    r.groups = &groups;
    r.reference = reference;
    return r;
  }
};

}  // namespace hypotrack::test
