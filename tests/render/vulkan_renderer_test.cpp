// The Vulkan backend against the Embree reference (and the naive loop) on random batches of
// real poses, chunking, device selection and the fallback. Validation layer on: any message
// fails. Skips only where no Vulkan device exists at all.
#include <gtest/gtest.h>

#include <cstdlib>
#include <string>
#include <tuple>

#include "hypotrack/render/verify.hpp"
#include "render/expect_same_results.hpp"
#include "render/render_fixtures.hpp"
#include "render/vulkan/vk_check.hpp"
#include "render/vulkan/vulkan_renderer.hpp"
#include "scoped_env.hpp"

namespace hypotrack {
namespace {

bool have_vulkan_device() {
  const VulkanSurvey survey = survey_vulkan_devices("");
  return survey.available && !survey.devices.empty();
}

#define REQUIRE_VULKAN() \
  if (!have_vulkan_device()) GTEST_SKIP() << "no Vulkan device on this machine"

std::string mocap(const char* name) { return std::string(HYPOTRACK_DATA_DIR) + "/mocap/" + name; }

// The committed walk's verify options: `batch` hypotheses at `frame` in `views` views.
VerifyOptions walk_options(int frame, int batch, int views = 1) {
  VerifyOptions o;
  o.bvh = mocap("cmu_131_01_start_walk_stop.bvh");
  o.frame = frame;
  o.batch = batch;
  o.views = views;
  return o;
}

using test::ScopedEnv;

void expect_targets(const VerifyReport& r) {
  const VerifyComparison& c = r.comparison;
  EXPECT_EQ(r.backend, "vulkan");
  EXPECT_TRUE(r.validation_messages.empty()) << r.validation_messages.front();
  EXPECT_GT(c.pixels, 0u);
  EXPECT_GE(c.label_agreement, 0.999);
  EXPECT_TRUE(c.boundary_only);
  EXPECT_LE(c.depth_max_rel_err, 1e-4);
  EXPECT_TRUE(c.hist_exact_where_labels_agree);
  EXPECT_TRUE(c.group_pixels_exact_where_labels_agree);
  EXPECT_LE(c.bc_max_abs_diff, 1e-5);
  EXPECT_TRUE(c.silhouette_within_disagreement);
  EXPECT_GT(c.histograms, 0u);
}

// (BVH file, frame, width, height, views, hypotheses, groups)
using Case = std::tuple<const char*, int, int, int, int, int, int>;
class VulkanVerify : public testing::TestWithParam<Case> {};

// Both placements of the reductions: in the kernel (a GPU's) and on the host (lavapipe's default).
TEST_P(VulkanVerify, MatchesEmbree) {
  REQUIRE_VULKAN();
  const auto [file, frame, width, height, views, batch, groups] = GetParam();
  VerifyOptions o;
  o.bvh = mocap(file);
  o.frame = frame;
  o.width = width;
  o.height = height;
  o.views = views;
  o.batch = batch;
  o.groups = groups;
  o.seed = 11 + frame;
  o.validation = true;
  for (const char* where : {"kernel", "host"}) {
    SCOPED_TRACE(where);
    const ScopedEnv env("HYPOTRACK_VULKAN_REDUCE", where);
    expect_targets(run_verify(o));
  }
}

std::string case_name(const testing::TestParamInfo<Case>& info) {
  const std::string file = std::get<0>(info.param);
  return file.substr(0, file.find('.')) + "_frame" + std::to_string(std::get<1>(info.param)) + "_" +
         std::to_string(std::get<2>(info.param)) + "x" + std::to_string(std::get<3>(info.param)) + "_views" +
         std::to_string(std::get<4>(info.param)) + "_groups" + std::to_string(std::get<6>(info.param));
}

// 15 groups (one per part) keep the histograms in global memory; 4 groups fit in shared memory.
INSTANTIATE_TEST_SUITE_P(
    RealPoses, VulkanVerify,
    testing::Values(Case{"cmu_131_01_start_walk_stop.bvh", 0, 160, 120, 1, 8, 0},
                    Case{"cmu_131_01_start_walk_stop.bvh", 200, 160, 120, 4, 4, 4},
                    Case{"cmu_01_01_forward_jumps.bvh", 60, 320, 240, 1, 4, 0},
                    Case{"cmu_02_01_walk_iclone.bvh", 30, 320, 240, 4, 2, 4},
                    Case{"cmu_60_12_salsa_lead_scaled.bvh", 100, 640, 480, 1, 2, 0},
                    Case{"cmu_131_01_start_walk_stop.bvh", 400, 640, 480, 4, 1, 4}),
    case_name);

// The naive loop evaluates the same float formulas in the same order: labels must agree exactly.
TEST(VulkanRenderer, AgreesExactlyWithNaiveLoop) {
  REQUIRE_VULKAN();
  VerifyOptions o;
  o.bvh = mocap("cmu_01_01_forward_jumps.bvh");
  o.frame = 10;
  o.batch = 6;
  o.views = 2;
  o.sigma_deg = 15.0;
  o.reference = "naive";
  o.validation = true;
  const VerifyReport r = run_verify(o);
  EXPECT_EQ(r.comparison.disagreeing, 0u);
  EXPECT_EQ(r.comparison.depth_max_rel_err, 0.0);
  EXPECT_EQ(r.comparison.hist_exact_fraction, 1.0);
  EXPECT_EQ(r.comparison.silhouette_max_abs_diff, 0u);
  EXPECT_LE(r.comparison.bc_max_abs_diff_all, 1e-6);
  EXPECT_TRUE(r.validation_messages.empty());
}

// Equal depths go to the lower part whatever the kinds (docs/rendering.md §3). The kernel runs
// cones before boxes and ellipsoids, so a box (part 0) and a cone (part 1) on one frame, whose
// z = 0 faces coincide and give the very same t, catch a kernel that lets the part rendered
// first keep a tie (a hand beside a thigh at 2500x2500 did).
TEST(VulkanRenderer, EqualDepthGoesToTheLowerPartWhateverItsKind) {
  REQUIRE_VULKAN();
  test::HandScene scene;
  const glm::dmat4 f = test::frame({0, 0, 2}, {0, 0, 1});
  scene.body.parts = {test::make_part("box", PrimitiveKind::Box, 0.2, 0.2, 1, 0.3, f),
                      test::make_part("cone", PrimitiveKind::Cone, 0.1, 0.1, 1, 0.3, f)};
  scene.views.push_back(test::pinhole(160, 120, 300.0));
  auto vulkan = make_vulkan_renderer(test::validated_vulkan());
  BatchResult v, e, n;
  vulkan->render(scene.request(), v);
  make_renderer(test::options("embree"))->render(scene.request(), e);
  make_renderer(test::options("naive"))->render(scene.request(), n);
  ASSERT_EQ(v.backend, "vulkan");
  const std::size_t centre = 60 * 160 + 80;
  EXPECT_EQ(label_part(e.labels[centre]), 0);
  EXPECT_EQ(label_region(e.labels[centre]), region_count(scene.body.parts[0]) - 2);   // its z = 0 face
  test::expect_same_results(e, n);
  test::expect_same_results(e, v);
  EXPECT_TRUE(vulkan->validation_messages().empty());
}

// A batch split over many dispatches gives the same results as one dispatch, and as the same
// hypotheses rendered in separate small batches.
// Items with more occupied bins than the shared list holds take the fallbacks: group counts
// from a dense scan, Bhattacharyya from the pixels (global histograms, no output), or from a
// dense scan (histogram output, or histograms in shared memory). All must equal the list path.
TEST(VulkanRenderer, OverflowingTheBinListDoesNotChangeResults) {
  REQUIRE_VULKAN();
  // 15 groups: histograms in global memory; 4: in shared memory; 6: in shared memory, leaving
  // too little of lavapipe's 32 KiB for the per-row spans unless the list is cut to 1 entry
  // (so the two renderers also compare the reduction with and without row spans).
  for (const int groups : {0, 4, 6}) {
    VerifyOptions o = walk_options(300, 6, 2);
    o.groups = groups;
    const VerifyScene scene = make_verify_scene(o);
    const RendererOptions ro = test::validated_vulkan();
    VulkanOptions in_kernel, tiny_list;
    in_kernel.reductions = tiny_list.reductions = VulkanOptions::Reductions::Kernel;
    tiny_list.max_bin_list = 1;
    auto listed = make_vulkan_renderer(ro, in_kernel);
    auto overflowing = make_vulkan_renderer(ro, tiny_list);
    for (const bool with_histograms : {true, false}) {
      BatchRequest request = scene.request(0, o.batch);
      if (!with_histograms) request.outputs = {};
      BatchResult a, b;
      listed->render(request, a);
      overflowing->render(request, b);
      overflowing->render(request, b);   // twice: the pixel fallback must leave the scratch zeroed
      ASSERT_EQ(b.backend, "vulkan");
      test::expect_same_results(a, b);
    }
    EXPECT_TRUE(listed->validation_messages().empty());
    EXPECT_TRUE(overflowing->validation_messages().empty());
  }
}

// A GPU runs 64 invocations per workgroup, lavapipe one subgroup (8), the largest ROIs more:
// the tiling (workgroup / 4 rows at a time, each pixel with one owner across the parts) must
// give the same results at every size. (lavapipe runs a workgroup's subgroups one after another
// between barriers, so a race between two owners of a pixel could only show on a GPU.)
TEST(VulkanRenderer, WorkgroupSizeDoesNotChangeResults) {
  REQUIRE_VULKAN();
  VerifyOptions o = walk_options(200, 6, 2);
  o.width = 320;
  o.height = 240;
  const VerifyScene scene = make_verify_scene(o);
  const RendererOptions ro = test::validated_vulkan();
  const BatchRequest request = scene.request(0, o.batch);
  BatchRequest scores_only = request;
  scores_only.outputs = {};
  VulkanOptions in_kernel;
  in_kernel.reductions = VulkanOptions::Reductions::Kernel;
  auto device_default = make_vulkan_renderer(ro, in_kernel);
  BatchResult a, a_scores;
  device_default->render(request, a);
  device_default->render(scores_only, a_scores);
  ASSERT_EQ(a.backend, "vulkan");
  for (const std::uint32_t wg : {64u, 256u}) {
    VulkanOptions v = in_kernel;
    v.min_workgroup = wg;
    auto renderer = make_vulkan_renderer(ro, v);
    BatchResult b, b_scores;
    renderer->render(request, b);
    ASSERT_EQ(vulkan_kernel_info(*renderer)->workgroup_size, wg);
    renderer->render(scores_only, b_scores);
    test::expect_same_results(a, b);
    EXPECT_EQ(b_scores.silhouettes, a_scores.silhouettes);
    EXPECT_EQ(b_scores.group_pixels, a_scores.group_pixels);
    EXPECT_EQ(b_scores.bhattacharyya, a_scores.bhattacharyya);
    EXPECT_TRUE(renderer->validation_messages().empty());
  }
  EXPECT_TRUE(device_default->validation_messages().empty());
  VulkanOptions odd;
  odd.min_workgroup = 12;
  EXPECT_THROW(make_vulkan_renderer(ro, odd), Error);
}

// The reductions in the kernel (a GPU's placement) and on the host (a CPU device's: the kernel
// only renders, cpu_reduction.cpp reduces the mapped scratch and re-zeroes it) give identical
// results on both kernel paths, with histograms in global and in shared memory, in chunks, and
// when a larger batch grows the scratch after a smaller one (its new part must be filled) or a
// scores call follows one that returned labels.
TEST(VulkanRenderer, HostAndKernelReductionsAgree) {
  REQUIRE_VULKAN();
  for (const int groups : {0, 4}) {
    VerifyOptions o = walk_options(250, 8, 2);
    o.groups = groups;
    const VerifyScene scene = make_verify_scene(o);
    const RendererOptions ro = test::validated_vulkan();
    VulkanOptions kernel, host;
    kernel.reductions = VulkanOptions::Reductions::Kernel;
    host.reductions = VulkanOptions::Reductions::Host;
    host.max_chunk_items = 5;
    auto in_kernel = make_vulkan_renderer(ro, kernel);
    auto on_host = make_vulkan_renderer(ro, host);
    for (const int batch : {3, 8})
      for (const bool full : {false, true, false}) {
        const BatchRequest request = scene.request(0, batch, full);
        BatchResult a, b;
        in_kernel->render(request, a);
        on_host->render(request, b);
        ASSERT_EQ(b.backend, "vulkan");
        test::expect_same_results(a, b);
      }
    EXPECT_FALSE(vulkan_kernel_info(*in_kernel)->host_reductions);
    EXPECT_TRUE(vulkan_kernel_info(*on_host)->host_reductions);
    EXPECT_TRUE(in_kernel->validation_messages().empty());
    EXPECT_TRUE(on_host->validation_messages().empty());
  }
  // lavapipe's default is the host; an unknown placement in the environment is an error.
  const VulkanSurvey survey = survey_vulkan_devices("");
  auto automatic = make_vulkan_renderer(test::validated_vulkan());
  BatchResult r;
  automatic->render(make_verify_scene(walk_options(250, 1)).request(0, 1, false), r);
  bool cpu = false;
  for (const VulkanDeviceInfo& d : survey.devices) cpu |= d.chosen && d.type == "cpu";
  EXPECT_EQ(vulkan_kernel_info(*automatic)->host_reductions, cpu);
  const ScopedEnv env("HYPOTRACK_VULKAN_REDUCE", "gpu");
  EXPECT_THROW(make_vulkan_renderer(test::validated_vulkan()), Error);
}

TEST(VulkanRenderer, ChunkingDoesNotChangeResults) {
  REQUIRE_VULKAN();
  const VerifyOptions o = walk_options(120, 12, 2);
  const VerifyScene scene = make_verify_scene(o);
  const RendererOptions ro = test::validated_vulkan();
  VulkanOptions one_chunk, small_chunks;
  one_chunk.reductions = small_chunks.reductions = VulkanOptions::Reductions::Kernel;
  small_chunks.max_chunk_items = 5;   // 24 items → 5 dispatches
  auto whole = make_vulkan_renderer(ro, one_chunk);
  auto chunked = make_vulkan_renderer(ro, small_chunks);
  BatchResult a, b;
  whole->render(scene.request(0, o.batch), a);
  chunked->render(scene.request(0, o.batch), b);
  ASSERT_EQ(a.backend, "vulkan");
  test::expect_same_results(a, b);

  // Without histogram output the kernel clears its scratch itself: results must not drift
  // between calls, and scores must equal those of the call that returned histograms.
  BatchRequest scores_only = scene.request(0, o.batch);
  scores_only.outputs = {};
  BatchResult c, d;
  chunked->render(scores_only, c);
  chunked->render(scores_only, d);
  EXPECT_EQ(c.silhouettes, a.silhouettes);
  EXPECT_EQ(c.group_pixels, a.group_pixels);
  EXPECT_EQ(c.bhattacharyya, a.bhattacharyya);
  EXPECT_EQ(d.bhattacharyya, a.bhattacharyya);

  // Hypotheses 4..7 alone equal the same items of the whole batch.
  BatchResult part;
  whole->render(scene.request(4, 4), part);
  const int V = o.views, G = a.groups;
  for (int h = 0; h < 4; ++h)
    for (int v = 0; v < V; ++v) {
      const std::size_t i = part.index(h, v), j = a.index(h + 4, v);
      EXPECT_EQ(part.silhouettes[i], a.silhouettes[j]);
      for (int g = 0; g < G; ++g) EXPECT_EQ(part.bhattacharyya[i * G + g], a.bhattacharyya[j * G + g]);
    }
  EXPECT_TRUE(whole->validation_messages().empty());
  EXPECT_TRUE(chunked->validation_messages().empty());
}

TEST(VulkanRenderer, ForcedDeviceFailureFallsBackToEmbreeOnce) {
  const VerifyScene scene = make_verify_scene(walk_options(0, 3));
  RendererOptions refused;
  refused.faults.fail_creation = true;
  testing::internal::CaptureStderr();
  auto renderer = make_vulkan_renderer(refused);
  BatchResult a, b;
  renderer->render(scene.request(0, 3), a);
  renderer->render(scene.request(0, 3), b);
  const std::string err = testing::internal::GetCapturedStderr();
  EXPECT_EQ(renderer->backend(), "embree");
  EXPECT_EQ(a.backend, "embree");
  EXPECT_EQ(b.backend, "embree");
  const std::string message = "falling back to the Embree renderer";
  ASSERT_NE(err.find(message), std::string::npos) << err;
  EXPECT_EQ(err.find(message), err.rfind(message)) << "said more than once: " << err;
  EXPECT_NE(err.find("an injected fault (DeviceFaults::fail_creation)"), std::string::npos) << err;

  // The fallback gives exactly the Embree renderer's results.
  test::expect_embree_results(scene.request(0, 3), a);
}

TEST(VulkanRenderer, LostDeviceIsRecreatedOnceThenEmbree) {
  REQUIRE_VULKAN();
  const VerifyScene scene = make_verify_scene(walk_options(0, 2));
  testing::internal::CaptureStderr();
  RendererOptions vulkan;
  vulkan.backend = "vulkan";
  vulkan.faults.lost_after_submissions = 0;   // every submission
  auto renderer = make_vulkan_renderer(vulkan);
  EXPECT_EQ(renderer->backend(), "vulkan");
  BatchResult a;
  renderer->render(scene.request(0, 2), a);
  const std::string err = testing::internal::GetCapturedStderr();
  EXPECT_EQ(a.backend, "embree");
  EXPECT_NE(err.find("recreating it once"), std::string::npos) << err;
  EXPECT_NE(err.find("falling back to the Embree renderer"), std::string::npos) << err;
  EXPECT_NE(err.find("VK_ERROR_DEVICE_LOST"), std::string::npos) << err;
}

TEST(VulkanDevices, SurveyExplainsEveryDevice) {
  REQUIRE_VULKAN();
  const VulkanSurvey any = survey_vulkan_devices("");
  int chosen = 0;
  for (const auto& d : any.devices) {
    EXPECT_FALSE(d.reason.empty()) << d.name;
    chosen += d.chosen ? 1 : 0;
  }
  EXPECT_EQ(chosen, 1);   // lavapipe (a CPU device) is accepted when it is the only one

  const VulkanSurvey none = survey_vulkan_devices("no-such-device");
  for (const auto& d : none.devices) {
    EXPECT_FALSE(d.chosen);
    EXPECT_NE(d.reason.find("not the requested device"), std::string::npos) << d.reason;
  }
  const VulkanSurvey by_index = survey_vulkan_devices("0");
  ASSERT_FALSE(by_index.devices.empty());
  EXPECT_TRUE(by_index.devices[0].chosen);
}

// Below make_renderer (which refuses a device that does not exist, auto_backend_test.cpp), the
// Vulkan backend treats a device it cannot open like any other device failure.
TEST(VulkanDevices, UnknownDeviceFallsBack) {
  RendererOptions ro;
  ro.device = "no-such-device";
  testing::internal::CaptureStderr();
  auto renderer = make_vulkan_renderer(ro);
  const std::string err = testing::internal::GetCapturedStderr();
  EXPECT_EQ(renderer->backend(), "embree");
  EXPECT_NE(err.find("no usable Vulkan device"), std::string::npos) << err;
}

TEST(VulkanCheck, ErrorNamesResultExpressionAndPlace) {
  try {
    VK_CHECK(VK_ERROR_DEVICE_LOST);
    FAIL() << "VK_CHECK did not throw";
  } catch (const vk::VulkanError& e) {
    const std::string what = e.what();
    EXPECT_EQ(e.result(), VK_ERROR_DEVICE_LOST);
    EXPECT_NE(what.find("VK_ERROR_DEVICE_LOST"), std::string::npos) << what;
    EXPECT_NE(what.find("vulkan_renderer_test.cpp:"), std::string::npos) << what;
    EXPECT_NE(what.find("VK_ERROR_DEVICE_LOST failed"), std::string::npos) << what;
  }
  EXPECT_NO_THROW(VK_CHECK(VK_SUCCESS));
}

TEST(VulkanRenderer, BadRequestIsAnErrorNotAFallback) {
  REQUIRE_VULKAN();
  const VerifyScene scene = make_verify_scene(walk_options(0, 1));
  auto renderer = make_vulkan_renderer(RendererOptions{});
  BatchRequest bad = scene.request(0, 1);
  bad.hypotheses = 2;   // more hypotheses than poses
  BatchResult r;
  EXPECT_THROW(renderer->render(bad, r), Error);
  EXPECT_EQ(renderer->backend(), "vulkan");
}

}  // namespace
}  // namespace hypotrack
