// fit_shape against frames rendered from a body whose radii are known: the primitive body with
// some parts scaled, painted and observed through the real pipeline (likelihood/synthetic), in
// four views around the walker.
#include "hypotrack/track/shape_fit.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "hypotrack/likelihood/synthetic.hpp"
#include "hypotrack/render/framing.hpp"
#include "hypotrack/util/error.hpp"
#include "track_fixtures.hpp"

namespace hypotrack::track_test {
namespace {

struct Scene {
  Walk walk;
  std::vector<double> pose;
  std::vector<Camera> views;
  std::unique_ptr<Renderer> renderer;

  Scene() {
    pose.assign(walk.bvh.motion.frame(700).begin(), walk.bvh.motion.frame(700).end());
    for (int v = 0; v < 4; ++v) views.push_back(front_camera(walk.bvh.skeleton, walk.body, pose, 160, 120, 0.7, 4.0, 0.4 + v * 1.5708));
    RendererOptions ro;
    ro.backend = "embree";
    renderer = make_renderer(ro);
  }
  // Frames of the body scaled by `truth`, and the fit of the mapping's body to them.
  ShapeFitSummary fit(const std::vector<glm::dvec2>& truth) {
    const BodyModel shown = scaled_body(walk.body, truth);
    const SyntheticFrames frames = render_synthetic_frames(*renderer, walk.bvh.skeleton, shown, pose, views);
    return fit_shape(*renderer, walk.bvh.skeleton, walk.body, pose, views, frames.observations);
  }
};

std::vector<glm::dvec2> ones(const BodyModel& body) { return std::vector<glm::dvec2>(body.parts.size(), glm::dvec2(1.0)); }

TEST(ShapeFit, RecoversTheRadiiOfAScaledBody) {
  Scene scene;
  const BodyModel& body = scene.walk.body;
  std::vector<glm::dvec2> truth = ones(body);
  const auto set = [&](const char* part, glm::dvec2 s) { truth[static_cast<std::size_t>(body.find(part))] = s; };
  set("torso", {1.25, 1.1});
  set("pelvis", {1.15, 1.15});
  set("left_upper_leg", {0.8, 0.8});
  set("right_upper_leg", {0.8, 0.8});
  set("left_lower_leg", {1.2, 1.2});
  set("right_lower_leg", {1.2, 1.2});
  set("left_upper_arm", {1.3, 1.3});
  const ShapeFitSummary fit = scene.fit(truth);
  EXPECT_GT(fit.iou_after, fit.iou_before + 0.05);
  EXPECT_GT(fit.iou_after, 0.85);
  // The large parts come back within 10 %; the head, hands and feet are too small at 160×120 to
  // bound, and only the product of the two semi-axes is seen well from some views.
  for (const char* part : {"torso", "pelvis", "left_upper_leg", "right_upper_leg", "left_lower_leg", "right_lower_leg"}) {
    const auto p = static_cast<std::size_t>(body.find(part));
    const double mean_fit = std::sqrt(fit.radius_scale[p].x * fit.radius_scale[p].y);
    const double mean_truth = std::sqrt(truth[p].x * truth[p].y);
    EXPECT_NEAR(mean_fit, mean_truth, 0.1 * mean_truth) << part << " fitted " << fit.radius_scale[p].x << ", "
                                                        << fit.radius_scale[p].y;
    std::cout << part << ": true " << mean_truth << ", fitted " << mean_fit << "\n";
  }
  std::cout << "shape fit: IoU " << fit.iou_before << " -> " << fit.iou_after << " in " << fit.renders << " renders, "
            << fit.ms << " ms\n";
}

TEST(ShapeFit, KeepsTheTrueBody) {
  Scene scene;
  const ShapeFitSummary fit = scene.fit(ones(scene.walk.body));
  EXPECT_GE(fit.iou_after, fit.iou_before);
  for (const char* part : {"torso", "pelvis", "left_upper_leg", "right_upper_leg"}) {
    const auto p = static_cast<std::size_t>(scene.walk.body.find(part));
    EXPECT_NEAR(std::sqrt(fit.radius_scale[p].x * fit.radius_scale[p].y), 1.0, 0.08) << part;
  }
}

TEST(ShapeFit, RejectsBadOptions) {
  ShapeFitOptions o;
  o.step = 1.5;
  EXPECT_THROW(o.validate(), Error);
  o = {};
  o.sweeps = 0;
  EXPECT_THROW(o.validate(), Error);
  const Walk walk;
  EXPECT_THROW(scaled_body(walk.body, std::vector<glm::dvec2>(3, glm::dvec2(1.0))), Error);
}

}  // namespace
}  // namespace hypotrack::track_test
