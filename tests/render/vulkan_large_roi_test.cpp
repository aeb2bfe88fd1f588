// The Vulkan backend at the largest sizes verify accepts: tall, wide and square regions of
// interest, 1 and 16 views, both kernel paths (labels, depth and histograms returned; scores
// only), bit for bit against Embree and the naive loop. lavapipe stops every loop of an
// invocation after 65535 iterations in all (vulkan_renderer.cpp): before the workgroup grew with
// the ROI, a 753×2036 ROI lost most of its reductions while its labels stayed right.
// Validation layer on: any message fails. Batch 1, so each case costs about a second of Embree.
#include <gtest/gtest.h>

#include <string>
#include <tuple>

#include "hypotrack/render/verify.hpp"
#include "render/vulkan/vulkan_renderer.hpp"

namespace hypotrack {
namespace {

bool have_vulkan_device() {
  const VulkanSurvey survey = survey_vulkan_devices("");
  return survey.available && !survey.devices.empty();
}

std::string mocap(const char* name) { return std::string(HYPOTRACK_DATA_DIR) + "/mocap/" + name; }

// Rolls every camera by 90° about its axis and rescales it so that the body, upright in the
// image before, lies across the whole width: a wide ROI.
void roll_cameras(VerifyScene& scene) {
  const glm::dmat3 roll(0, -1, 0, 1, 0, 0, 0, 0, 1);   // camera (x, y, z) → (y, −x, z)
  for (Camera& c : scene.cameras) {
    const double scale = static_cast<double>(c.width) / c.height;
    c.R = roll * c.R;
    c.t = roll * c.t;
    c.fx *= scale;
    c.fy *= scale;
    c.cx = c.width / 2.0;
    c.cy = c.height / 2.0;
  }
}

// Both kernel paths of `test` against `reference`, strict rule.
void expect_identical(const VerifyScene& scene, const std::string& reference_backend, bool host_reductions) {
  RendererOptions vk;
  vk.backend = "vulkan";
  vk.validation = true;
  VulkanOptions where;
  where.reductions = host_reductions ? VulkanOptions::Reductions::Host : VulkanOptions::Reductions::Kernel;
  auto test = make_vulkan_renderer(vk, where);
  RendererOptions ro;
  ro.backend = reference_backend;
  auto reference = make_renderer(ro);
  VerifyComparison c;
  for (const bool full : {true, false}) {
    const BatchRequest request = scene.request(0, 1, full);
    BatchResult a, b;
    reference->render(request, a);
    test->render(request, b);
    ASSERT_EQ(b.backend, "vulkan");
    for (const auto& s : b.silhouettes) EXPECT_GT(s.model_pixels, 0u);
    c.merge(full ? compare_results(request, a, b) : compare_scores(request, a, b));
    if (full)
      for (std::size_t i = 0; i < a.rois.size(); ++i)   // the ROIs are as large as the case means them to be
        testing::Test::RecordProperty("roi" + std::to_string(i), std::to_string(a.rois[i].width()) + "x" + std::to_string(a.rois[i].height()));
  }
  EXPECT_EQ(c.disagreeing, 0u);
  EXPECT_EQ(c.depth_differing, 0u);
  EXPECT_TRUE(c.group_pixels_exact);
  EXPECT_EQ(c.histograms_exact, c.histograms);
  EXPECT_EQ(c.silhouette_max_abs_diff, 0u);
  EXPECT_LE(c.bc_max_abs_diff_all, kStrictBcTolerance);
  EXPECT_EQ(c.score_silhouette_max_abs_diff, 0u);
  EXPECT_EQ(c.score_group_pixels_max_abs_diff, 0u);
  EXPECT_LE(c.score_bc_max_abs_diff_all, kStrictBcTolerance);
  EXPECT_TRUE(c.meets_targets(true));
  const auto messages = test->validation_messages();
  EXPECT_TRUE(messages.empty()) << messages.front();
}

// (width, height, views, wide, reference, reductions on the host)
using Case = std::tuple<int, int, int, bool, const char*, bool>;
class LargeRoi : public testing::TestWithParam<Case> {};

TEST_P(LargeRoi, IdenticalToTheReference) {
  if (!have_vulkan_device()) GTEST_SKIP() << "no Vulkan device on this machine";
  const auto [width, height, views, wide, reference, host] = GetParam();
  VerifyOptions o;
  o.bvh = mocap("cmu_131_01_start_walk_stop.bvh");
  o.frame = 200;
  o.batch = 1;
  o.width = width;
  o.height = height;
  o.views = views;
  o.seed = 5;
  VerifyScene scene = make_verify_scene(o);
  if (wide) roll_cameras(scene);
  expect_identical(scene, reference, host);
}

std::string case_name(const testing::TestParamInfo<Case>& info) {
  const auto [width, height, views, wide, reference, host] = info.param;
  return std::to_string(width) + "x" + std::to_string(height) + "_views" + std::to_string(views) +
         (wide ? "_wide" : "") + "_" + reference + (host ? "_host" : "_kernel");
}

// The failing sizes (2500² and 3000²), a tall and a wide ROI, the largest image (8192²:
// a 2414×6558 ROI) and 16 views, with the reductions in the kernel (whose loops lavapipe
// budgets); with lavapipe's default, on the host, the square and the 16 views.
INSTANTIATE_TEST_SUITE_P(
    Sizes, LargeRoi,
    testing::Values(Case{2500, 2500, 1, false, "embree", false}, Case{2500, 2500, 1, false, "naive", false},
                    Case{3000, 3000, 1, false, "embree", false}, Case{2048, 8192, 1, false, "embree", false},
                    Case{8192, 2560, 1, true, "embree", false}, Case{8192, 8192, 1, false, "embree", false},
                    Case{1024, 1024, 16, false, "embree", false}, Case{2500, 2500, 1, false, "naive", true},
                    Case{1024, 1024, 16, false, "embree", true}),
    case_name);

}  // namespace
}  // namespace hypotrack
