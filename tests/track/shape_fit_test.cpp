// fit_shape against frames rendered from a body whose shape is known: the primitive body with
// some parts scaled, lengthened or moved, painted and observed through the real pipeline
// (likelihood/synthetic), in four views around the walker.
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
  // Frames of the body shaped by `truth`, and the fit of the mapping's body to them.
  ShapeFitSummary fit(const std::vector<PartShape>& truth, const ShapeFitOptions& options = {}) {
    const BodyModel shown = shaped_body(walk.body, truth);
    const SyntheticFrames frames = render_synthetic_frames(*renderer, walk.bvh.skeleton, shown, pose, views);
    return fit_shape(*renderer, walk.bvh.skeleton, walk.body, pose, views, frames.observations, options);
  }
};

std::vector<PartShape> ones(const BodyModel& body) { return std::vector<PartShape>(body.parts.size()); }

TEST(ShapeFit, RecoversTheRadiiOfAScaledBody) {
  Scene scene;
  const BodyModel& body = scene.walk.body;
  std::vector<PartShape> truth = ones(body);
  const auto set = [&](const char* part, glm::dvec2 s) { truth[static_cast<std::size_t>(body.find(part))].radius = s; };
  set("torso", {1.25, 1.1});
  set("pelvis", {1.15, 1.15});
  set("left_upper_leg", {0.8, 0.8});
  set("right_upper_leg", {0.8, 0.8});
  set("left_lower_leg", {1.2, 1.2});
  set("right_lower_leg", {1.2, 1.2});
  set("left_upper_arm", {1.3, 1.3});
  ShapeFitOptions radii;
  radii.lengths = false;
  const ShapeFitSummary fit = scene.fit(truth, radii);
  EXPECT_GT(fit.iou_after, fit.iou_before + 0.05);
  EXPECT_GT(fit.iou_after, 0.85);
  // The large parts come back within 10 %; the head, hands and feet are too small at 160×120 to
  // bound, and only the product of the two semi-axes is seen well from some views.
  for (const char* part : {"torso", "pelvis", "left_upper_leg", "right_upper_leg", "left_lower_leg", "right_lower_leg"}) {
    const auto p = static_cast<std::size_t>(body.find(part));
    const double mean_fit = std::sqrt(fit.shape[p].radius.x * fit.shape[p].radius.y);
    const double mean_truth = std::sqrt(truth[p].radius.x * truth[p].radius.y);
    EXPECT_NEAR(mean_fit, mean_truth, 0.1 * mean_truth) << part << " fitted " << fit.shape[p].radius.x << ", "
                                                        << fit.shape[p].radius.y;
    std::cout << part << ": true " << mean_truth << ", fitted " << mean_fit << "\n";
  }
  std::cout << "shape fit: IoU " << fit.iou_before << " -> " << fit.iou_after << " in " << fit.renders << " renders, "
            << fit.ms << " ms\n";
}

TEST(ShapeFit, RecoversTheLengthsAndPlacementOfAReshapedBody) {
  Scene scene;
  const BodyModel& body = scene.walk.body;
  std::vector<PartShape> truth = ones(body);
  const auto at = [&](const char* part) -> PartShape& { return truth[static_cast<std::size_t>(body.find(part))]; };
  at("torso").length = 1.2;
  at("pelvis").shift = {0.0, 0.0, -0.06};   // 6 cm lower along its bone
  at("head").shift = {0.0, 0.0, 0.04};
  for (const char* leg : {"left_lower_leg", "right_lower_leg"}) at(leg).length = 0.85;
  const ShapeFitSummary fit = scene.fit(truth);
  EXPECT_GT(fit.iou_after, 0.9);
  const auto fitted = [&](const char* part) { return fit.shape[static_cast<std::size_t>(body.find(part))]; };
  // Where the primitive starts and ends along its bone is what the outlines show (a longer part
  // and a shifted shorter one can draw nearly the same silhouette), so those are checked.
  const auto start_of = [&](const char* part, const PartShape& s) {   // the mapping's offset along the part's z, plus the shift
    const glm::dmat4& offset = body.parts[static_cast<std::size_t>(body.find(part))].offset;
    return glm::dot(glm::dvec3(offset[2]), glm::dvec3(offset[3])) + s.shift.z;
  };
  const auto end_of = [&](const char* part, const PartShape& s) {
    return start_of(part, s) + s.length * body.parts[static_cast<std::size_t>(body.find(part))].primitive.length;
  };
  EXPECT_NEAR(fitted("torso").length, 1.2, 0.06);
  EXPECT_NEAR(end_of("torso", fitted("torso")), end_of("torso", at("torso")), 0.015);
  // The pelvis's lower end sits between the thighs, seen less sharply than its top.
  EXPECT_NEAR(start_of("pelvis", fitted("pelvis")), start_of("pelvis", at("pelvis")), 0.03);
  EXPECT_NEAR(end_of("pelvis", fitted("pelvis")), end_of("pelvis", at("pelvis")), 0.015);
  EXPECT_NEAR(end_of("head", fitted("head")), end_of("head", at("head")), 0.015);
  // A lower leg's far end is hidden in the foot: its length within 10 %.
  EXPECT_NEAR(fitted("left_lower_leg").length, 0.85, 0.085);
  std::cout << "reshaped: torso length " << fitted("torso").length << " for 1.2; pelvis from " << start_of("pelvis", fitted("pelvis"))
            << " to " << end_of("pelvis", fitted("pelvis")) << " m for " << start_of("pelvis", at("pelvis")) << " to "
            << end_of("pelvis", at("pelvis")) << "; head top " << end_of("head", fitted("head")) << " m for "
            << end_of("head", at("head")) << "; lower leg length " << fitted("left_lower_leg").length << " for 0.85; IoU "
            << fit.iou_before << " -> " << fit.iou_after << " in " << fit.renders << " renders, " << fit.ms << " ms\n";
  // The radii alone cannot make up for it.
  ShapeFitOptions radii;
  radii.lengths = false;
  EXPECT_LT(scene.fit(truth, radii).iou_after, fit.iou_after - 0.02);
}

TEST(ShapeFit, KeepsTheTrueBody) {
  Scene scene;
  const ShapeFitSummary fit = scene.fit(ones(scene.walk.body));
  EXPECT_GE(fit.iou_after, fit.iou_before);
  for (const char* part : {"torso", "pelvis", "left_upper_leg", "right_upper_leg"}) {
    const PartShape& s = fit.shape[static_cast<std::size_t>(scene.walk.body.find(part))];
    EXPECT_NEAR(std::sqrt(s.radius.x * s.radius.y), 1.0, 0.08) << part;
    EXPECT_NEAR(s.length, 1.0, 0.08) << part;
    EXPECT_LT(glm::length(s.shift), 0.03) << part;
  }
}

TEST(ShapeFit, RejectsBadOptions) {
  ShapeFitOptions o;
  o.step = 1.5;
  EXPECT_THROW(o.validate(), Error);
  o = {};
  o.sweeps = 0;
  EXPECT_THROW(o.validate(), Error);
  o = {};
  o.max_shift = -0.1;
  EXPECT_THROW(o.validate(), Error);
  const Walk walk;
  EXPECT_THROW(shaped_body(walk.body, std::vector<PartShape>(3)), Error);
}

}  // namespace
}  // namespace hypotrack::track_test
