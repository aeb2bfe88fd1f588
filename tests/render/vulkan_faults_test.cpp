// Device faults injected through RendererOptions::faults (docs/hardening.md), validation layer
// on: lost_after_submissions = N (every submission of a device after its first N reports
// VK_ERROR_DEVICE_LOST) and out_of_memory_above_items = K (a chunk of more than K items runs
// out of device memory).
#include <gtest/gtest.h>

#include <functional>
#include <string>

#include "hypotrack/render/verify.hpp"
#include "render/expect_same_results.hpp"
#include "render/render_fixtures.hpp"
#include "render/vulkan/vulkan_renderer.hpp"

namespace hypotrack {
namespace {

bool have_vulkan_device() {
  const VulkanSurvey survey = survey_vulkan_devices("");
  return survey.available && !survey.devices.empty();
}

VerifyScene scene_of(int batch) {
  VerifyOptions o;
  o.bvh = std::string(HYPOTRACK_DATA_DIR) + "/mocap/cmu_131_01_start_walk_stop.bvh";
  o.frame = 120;
  o.batch = batch;
  o.views = 2;
  return make_verify_scene(o);
}

// Validated Vulkan with the faults `set` injects.
RendererOptions with_faults(const std::function<void(DeviceFaults&)>& set) {
  RendererOptions o = test::validated_vulkan();
  set(o.faults);
  return o;
}

// What `run` writes to stderr.
std::string stderr_of(const std::function<void()>& run) {
  testing::internal::CaptureStderr();
  run();
  return testing::internal::GetCapturedStderr();
}

// One batch in 2-item chunks (three submissions per try): the second chunk loses the device,
// the recreated device loses it on its second chunk too, and the whole batch comes from Embree,
// bit for bit as Embree renders it.
TEST(VulkanFaults, DeviceLostMidBatchGivesEmbreesResult) {
  if (!have_vulkan_device()) GTEST_SKIP() << "no Vulkan device on this machine";
  const VerifyScene scene = scene_of(3);
  VulkanOptions chunks;
  chunks.max_chunk_items = 2;
  std::unique_ptr<Renderer> renderer;
  BatchResult lost;
  const std::string err = stderr_of([&] {
    renderer = make_vulkan_renderer(with_faults([](DeviceFaults& f) { f.lost_after_submissions = 1; }), chunks);
    renderer->render(scene.request(0, 3), lost);
  });
  EXPECT_NE(err.find("VK_ERROR_DEVICE_LOST"), std::string::npos) << err;
  EXPECT_NE(err.find("an injected fault: DeviceFaults::lost_after_submissions"), std::string::npos) << err;
  EXPECT_NE(err.find("recreating it once"), std::string::npos) << err;
  EXPECT_NE(err.find("falling back to the Embree renderer"), std::string::npos) << err;
  EXPECT_EQ(lost.backend, "embree");
  EXPECT_EQ(renderer->backend(), "embree");
  const auto messages = renderer->validation_messages();
  EXPECT_TRUE(messages.empty()) << messages.front();

  test::expect_embree_results(scene.request(0, 3), lost);
}

// Out of device memory for chunks of more than 3 items: the batch of 12 items (6 hypotheses ×
// 2 views) is split, 12 → 6 → 3 items per chunk, and stays on Vulkan with the results of one
// whole-batch dispatch, bit for bit; the next batch starts at the smaller chunks.
TEST(VulkanFaults, OutOfDeviceMemorySplitsTheBatch) {
  if (!have_vulkan_device()) GTEST_SKIP() << "no Vulkan device on this machine";
  const VerifyScene scene = scene_of(6);
  BatchResult whole;
  make_vulkan_renderer(test::validated_vulkan())->render(scene.request(0, 6), whole);
  ASSERT_EQ(whole.backend, "vulkan");

  std::unique_ptr<Renderer> renderer;
  BatchResult split, again;
  const std::string first = stderr_of([&] {
    renderer = make_vulkan_renderer(with_faults([](DeviceFaults& f) { f.out_of_memory_above_items = 3; }));
    renderer->render(scene.request(0, 6), split);
  });
  testing::internal::CaptureStderr();
  renderer->render(scene.request(0, 6), again);   // starts at the smaller chunks: nothing to say
  const std::string second = testing::internal::GetCapturedStderr();
  EXPECT_NE(first.find("VK_ERROR_OUT_OF_DEVICE_MEMORY"), std::string::npos) << first;
  EXPECT_NE(first.find("an injected fault: DeviceFaults::out_of_memory_above_items = 3"), std::string::npos) << first;
  EXPECT_NE(first.find("splitting the batch into chunks of 6 items"), std::string::npos) << first;
  EXPECT_NE(first.find("splitting the batch into chunks of 3 items"), std::string::npos) << first;
  EXPECT_EQ(first.find("falling back"), std::string::npos) << first;
  EXPECT_EQ(second, "");
  EXPECT_EQ(split.backend, "vulkan");
  test::expect_same_results(whole, split);
  test::expect_same_results(whole, again);
  const auto messages = renderer->validation_messages();
  EXPECT_TRUE(messages.empty()) << messages.front();
}

// Out of memory even for one-item chunks: the device failure ends Vulkan, Embree renders the
// batch, never a crash.
TEST(VulkanFaults, OutOfDeviceMemoryForOneItemFallsBackToEmbree) {
  if (!have_vulkan_device()) GTEST_SKIP() << "no Vulkan device on this machine";
  const VerifyScene scene = scene_of(2);
  std::unique_ptr<Renderer> renderer;
  BatchResult r;
  const std::string err = stderr_of([&] {
    renderer = make_vulkan_renderer(with_faults([](DeviceFaults& f) { f.out_of_memory_above_items = 0; }));
    renderer->render(scene.request(0, 2), r);
  });
  EXPECT_NE(err.find("splitting the batch into chunks of 1 items"), std::string::npos) << err;
  EXPECT_NE(err.find("falling back to the Embree renderer"), std::string::npos) << err;
  EXPECT_EQ(r.backend, "embree");
  test::expect_embree_results(scene.request(0, 2), r);
}

}  // namespace
}  // namespace hypotrack
