#pragma once
// What the init tests share: a pose of a committed motion with its true markers, the primitive
// body of that pose rendered in a ring of views through the real observation pipeline
// (likelihood/synthetic), and how far a found pose lies from the truth.
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "hypotrack/init/initialise.hpp"
#include "hypotrack/io/bvh.hpp"
#include "hypotrack/likelihood/synthetic.hpp"
#include "hypotrack/model/body_model.hpp"
#include "hypotrack/render/renderer.hpp"

namespace hypotrack::init_test {

// data/mocap/`file` at `frame`: the file, its body, the frame and its HumanEva markers.
struct PosedMotion {
  BvhFile bvh;
  BodyModel body;
  std::vector<double> frame;
  std::vector<glm::dvec3> markers;
};

inline PosedMotion posed_motion(const std::string& file, int frame) {
  PosedMotion m;
  m.bvh = read_bvh(std::string(HYPOTRACK_DATA_DIR) + "/mocap/" + file);
  m.body = build_body_model(m.bvh.skeleton);
  const auto f = m.bvh.motion.frame(frame);
  m.frame.assign(f.begin(), f.end());
  m.markers = humaneva_markers(m.bvh.skeleton, m.body, m.frame);
  return m;
}

// The pose seen by `views` cameras of width × height on a 4.5 m ring 1.6 m up, looking at the
// pelvis' vertical 0.95 m up, and its frames as the observation pipeline sees them; the renderer
// (Embree) stays for searches.
struct RenderedScene : PosedMotion {
  std::vector<Camera> cameras;
  std::unique_ptr<Renderer> renderer;
  SyntheticFrames frames;
};

inline RenderedScene rendered_scene(const std::string& file, int frame, int views, int width, int height) {
  RenderedScene s{posed_motion(file, frame), {}, {}, {}};
  const glm::dvec3 pelvis = s.markers[0];
  for (int v = 0; v < views; ++v) {
    const double a = 0.35 + v * 2.0 * M_PI / views;
    const glm::dvec3 eye(pelvis.x + 4.5 * std::sin(a), 1.6, pelvis.z + 4.5 * std::cos(a));
    s.cameras.push_back(look_at_camera(width, height, eye, {pelvis.x, 0.95, pelvis.z}, 2.5, 0.9));
    s.cameras.back().name = "cam" + std::to_string(v + 1);
  }
  RendererOptions ro;
  ro.backend = "embree";
  s.renderer = make_renderer(ro);
  s.frames = render_synthetic_frames(*s.renderer, s.bvh.skeleton, s.body, s.frame, s.cameras);
  return s;
}

// Mean distance of corresponding markers in mm; `root_aligned`: a moved so its pelvis is b's.
inline double mpjpe_mm(const std::vector<glm::dvec3>& a, const std::vector<glm::dvec3>& b, bool root_aligned = false) {
  const glm::dvec3 shift = root_aligned ? a[0] - b[0] : glm::dvec3(0.0);
  double sum = 0.0;
  for (std::size_t k = 0; k < a.size(); ++k) sum += glm::length(a[k] - b[k] - shift);
  return 1000.0 * sum / static_cast<double>(a.size());
}

// The HumanEva markers of the pose init found, on the skeleton it found.
inline std::vector<glm::dvec3> found_markers(const InitResult& r) {
  return humaneva_markers(r.pose.skeleton.skeleton, build_body_model(r.pose.skeleton.skeleton), r.pose.frame);
}

}  // namespace hypotrack::init_test
