// Analytic cases, run on both CPU backends: projected areas, occlusion, region ids.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "render/render_fixtures.hpp"

namespace hypotrack {
namespace {

using test::frame;
using test::make_part;

class Analytic : public ::testing::TestWithParam<std::string> {
protected:
  BatchResult render(const test::HandScene& scene) {
    RendererOptions options;
    options.backend = GetParam();
    auto renderer = make_renderer(options);
    BatchResult result;
    renderer->render(scene.request(), result);
    EXPECT_EQ(result.backend, GetParam());
    return result;
  }
  static std::uint32_t label_at(const BatchResult& r, const Camera& cam, int x, int y) {
    return r.labels[r.image_offsets[0] + static_cast<std::size_t>(y) * cam.width + x];
  }
  static float depth_at(const BatchResult& r, const Camera& cam, int x, int y) {
    return r.depth[r.image_offsets[0] + static_cast<std::size_t>(y) * cam.width + x];
  }
};

TEST_P(Analytic, SphereProjectsToDiscOfPredictedRadius) {
  test::HandScene scene;
  const double r = 0.2, D = 3.0, f = 500.0;
  scene.body.parts.push_back(
      make_part("head", PrimitiveKind::Ellipsoid, r, r, 1.0, 2 * r, frame({0, 0, D - r}, {0, 0, 1})));
  scene.views.push_back(test::pinhole(320, 240, f));
  const BatchResult res = render(scene);
  // The tangent cone of a sphere on the optical axis meets the image in a disc of this radius.
  const double radius_px = f * r / std::sqrt(D * D - r * r);
  const double expected = std::numbers::pi * radius_px * radius_px;
  EXPECT_NEAR(res.silhouettes[0].model_pixels, expected, 0.01 * expected);
  EXPECT_EQ(res.group_pixels[0], res.silhouettes[0].model_pixels);
  // Centre depth is the near pole.
  EXPECT_NEAR(depth_at(res, scene.views[0], 160, 120), D - r, 1e-3);
  // The ROI holds the disc and not much more.
  const Roi& roi = res.rois[0];
  EXPECT_LE(roi.x0, 160 - radius_px);
  EXPECT_GE(roi.x1, 160 + radius_px);
  EXPECT_LT(roi.width(), 2 * radius_px + 20);
}

TEST_P(Analytic, CylinderSilhouetteArea) {
  // Orthographic view of a cylinder lying across the view: a 2a × length rectangle.
  test::HandScene scene;
  const double a = 0.1, length = 0.5, scale = 200.0;
  scene.body.parts.push_back(
      make_part("torso", PrimitiveKind::Cone, a, a, 1.0, length, frame({-0.25, 0, 2}, {1, 0, 0}, {0, 0, -1})));
  scene.views.push_back(test::orthographic(200, 100, scale));
  const BatchResult res = render(scene);
  const double expected = (2 * a * scale) * (length * scale);
  EXPECT_NEAR(res.silhouettes[0].model_pixels, expected, 0.01 * expected);
  // Perimeter of the 40 × 100 rectangle.
  EXPECT_NEAR(res.silhouettes[0].outline_pixels, 2 * (40 + 100) - 4, 8);

  // A perspective view of a long cylinder across the axis at distance D: width ≈ 2 f a / D.
  test::HandScene persp;
  persp.body.parts.push_back(
      make_part("torso", PrimitiveKind::Cone, 0.05, 0.05, 1.0, 0.4, frame({-0.2, 0, 5}, {1, 0, 0}, {0, 0, -1})));
  persp.views.push_back(test::pinhole(200, 100, 1000.0));
  const BatchResult pr = render(persp);
  int across = 0;
  for (int y = 0; y < 100; ++y) across += label_at(pr, persp.views[0], 100, y) != 0;
  const double width_px = 2 * 1000.0 * 0.05 / std::sqrt(25.0 - 0.0025);
  EXPECT_NEAR(across, width_px, 1.0);
  const double area = width_px * 0.4 * 1000.0 / 5.0;
  EXPECT_NEAR(pr.silhouettes[0].model_pixels, area, 0.02 * area);
}

TEST_P(Analytic, NearerPartOccludesWhateverItsIndex) {
  for (int near_first = 0; near_first < 2; ++near_first) {
    test::HandScene scene;
    const Part near_part = make_part("near", PrimitiveKind::Ellipsoid, 0.1, 0.1, 1, 0.2, frame({0, 0, 1.9}, {0, 0, 1}));
    const Part far_part = make_part("far", PrimitiveKind::Ellipsoid, 0.3, 0.3, 1, 0.6, frame({0.05, 0, 2.7}, {0, 0, 1}));
    if (near_first) {
      scene.body.parts = {near_part, far_part};
    } else {
      scene.body.parts = {far_part, near_part};
    }
    scene.views.push_back(test::pinhole(160, 120, 300.0));
    const BatchResult res = render(scene);
    const int near_index = near_first ? 0 : 1;
    const Camera& cam = scene.views[0];
    EXPECT_EQ(label_part(label_at(res, cam, 80, 60)), near_index);
    EXPECT_NEAR(depth_at(res, cam, 80, 60), 1.9, 1e-3);
    // Beside the small sphere, the big one shows, further away.
    EXPECT_EQ(label_part(label_at(res, cam, 80 + 30, 60)), 1 - near_index);
    EXPECT_GT(depth_at(res, cam, 80 + 30, 60), 2.7);
    EXPECT_EQ(label_at(res, cam, 2, 2), kBackgroundLabel);
    EXPECT_EQ(depth_at(res, cam, 2, 2), 0.0f);
  }
}

TEST_P(Analytic, RegionsAdvanceAlongLAndAroundTheta) {
  // A cylinder lying along image +x, its part x axis pointing at the camera (−z): the visible
  // half spans θ ∈ [−90°, 90°] with θ = 0 facing the camera; l runs left to right.
  test::HandScene scene;
  const int L = 5, T = 8;
  scene.body.parts.push_back(make_part("torso", PrimitiveKind::Cone, 0.1, 0.1, 1.0, 1.0,
                                       frame({-0.5, 0, 3}, {1, 0, 0}, {0, 0, -1}), L, T));
  scene.views.push_back(test::orthographic(240, 60, 200.0));
  const BatchResult res = render(scene);
  const Camera& cam = scene.views[0];
  // Along l (the middle row): l index never decreases and takes every value.
  int last_l = -1, distinct = 0;
  for (int x = 0; x < 240; ++x) {
    const std::uint32_t lab = label_at(res, cam, x, 30);
    if (lab == 0) continue;
    const int l = label_region(lab) / T;
    ASSERT_GE(l, last_l);
    distinct += l != last_l;
    last_l = l;
  }
  EXPECT_EQ(distinct, L);
  // Around θ (a column): part y = z × x = (1,0,0) × (0,0,−1) = (0, 1, 0), so image y grows with
  // θ: sectors 6, 7 (θ < 0) above the axis row, then 0, 1 below.
  std::vector<int> sectors;
  for (int y = 0; y < 60; ++y) {
    const std::uint32_t lab = label_at(res, cam, 120, y);
    if (lab == 0) continue;
    const int s = label_region(lab) % T;
    if (sectors.empty() || sectors.back() != s) sectors.push_back(s);
  }
  EXPECT_EQ(sectors, (std::vector<int>{6, 7, 0, 1}));
}

TEST_P(Analytic, CapsHaveTheirOwnRegions) {
  const int L = 4, T = 8;
  for (int towards = 0; towards < 2; ++towards) {
    test::HandScene scene;
    // Axis along the optical axis: pointing away, the camera sees the z = 0 cap, else z = length.
    const glm::dmat4 f = towards ? frame({0, 0, 3.0}, {0, 0, -1}) : frame({0, 0, 2.5}, {0, 0, 1});
    scene.body.parts.push_back(make_part("torso", PrimitiveKind::Cone, 0.1, 0.1, 0.8, 0.5, f, L, T));
    scene.views.push_back(test::pinhole(100, 100, 300.0));
    const BatchResult res = render(scene);
    const std::uint32_t centre = label_at(res, scene.views[0], 50, 50);
    EXPECT_EQ(label_part(centre), 0);
    EXPECT_EQ(label_region(centre), L * T + towards);
    EXPECT_NEAR(depth_at(res, scene.views[0], 50, 50), 2.5, 1e-4);
  }
  // A box seen end-on shows its z = 0 face as the cap region.
  test::HandScene box;
  box.body.parts.push_back(make_part("pelvis", PrimitiveKind::Box, 0.1, 0.05, 1, 0.3, frame({0, 0, 2}, {0, 0, 1}), L, T));
  box.views.push_back(test::pinhole(100, 100, 300.0));
  const BatchResult res = render(box);
  EXPECT_EQ(label_region(label_at(res, box.views[0], 50, 50)), L * T);
}

INSTANTIATE_TEST_SUITE_P(CpuBackends, Analytic, ::testing::Values("embree", "naive"),
                         [](const auto& param_info) { return param_info.param; });

}  // namespace
}  // namespace hypotrack
