// Vulkan device loss in the middle of a tracked sequence, injected through the tracker's
// TrackerOptions::faults.lost_after_submissions = N (every submission of a device after its
// first N reports VK_ERROR_DEVICE_LOST): the renderer names the error, recreates the device once, loses
// it again and goes on with Embree; the tracker finishes the sequence with the warning on
// stderr. The renderer's side is tests/render/vulkan_faults_test.cpp. Validation layer on.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>

#include "hypotrack/track/track_output.hpp"
#include "render/vulkan/vulkan_renderer.hpp"
#include "synthetic_sequence.hpp"

namespace hypotrack::track_test {
namespace {

bool have_vulkan_device() {
  const VulkanSurvey survey = survey_vulkan_devices("");
  return survey.available && !survey.devices.empty();
}

void expect_fell_back(const std::string& err) {
  EXPECT_NE(err.find("VK_ERROR_DEVICE_LOST"), std::string::npos) << err;
  EXPECT_NE(err.find("an injected fault: DeviceFaults::lost_after_submissions"), std::string::npos) << err;
  EXPECT_NE(err.find("recreating it once"), std::string::npos) << err;
  EXPECT_NE(err.find("falling back to the Embree renderer"), std::string::npos) << err;
}

// A tracked sequence whose device is lost after `lost_after_submissions` submissions: every
// frame is tracked, the summary names the Embree device, the first (given) pose is exact, and
// every frame is the one the same sequence tracked on Embree alone gives: the backends' scores
// are bit-identical (render/bhattacharyya_fixed.hpp), so the searches take the same path.
TEST(DeviceLoss, TrackerContinuesOnEmbree) {
  if (!have_vulkan_device()) GTEST_SKIP() << "no Vulkan device on this machine";
  const auto root = std::filesystem::temp_directory_path() / ("hypotrack_device_loss_test_" + std::to_string(::getpid()));
  const SyntheticSequence seq = make_synthetic_sequence(root / "seq", 2, 3);
  const auto job = [&](const std::string& out, const std::string& backend) {
    TrackJob j = sequence_job(seq, root / out, backend);
    j.options.validation = true;
    j.options.scale = 0.5;
    return j;
  };
  TrackJob lost = job("lost", "vulkan");
  const TrackJob embree = job("embree", "embree");
  lost.options.faults.lost_after_submissions = 10;   // in the second tracked frame, and again after the recreation
  testing::internal::CaptureStderr();
  const nlohmann::json summary = run_track(lost);
  const std::string err = testing::internal::GetCapturedStderr();
  const nlohmann::json reference = run_track(embree);
  expect_fell_back(err);
  EXPECT_EQ(summary["frames"], seq.frames);
  EXPECT_EQ(summary["device"], reference["device"]);

  const auto a = read_jsonl(lost.out / "frames.jsonl"), b = read_jsonl(embree.out / "frames.jsonl");
  ASSERT_EQ(a.size(), b.size());
  EXPECT_LT(mpjpe_mm(markers_of(a[0]), markers_of(b[0])), 1e-9);
  for (std::size_t k = 1; k < a.size(); ++k) {
    EXPECT_EQ(a[k]["score"].get<double>(), b[k]["score"].get<double>()) << "frame " << k;
    EXPECT_LT(mpjpe_mm(markers_of(a[k]), markers_of(b[k])), 1.0) << "frame " << k;
  }
  std::filesystem::remove_all(root);
}

}  // namespace
}  // namespace hypotrack::track_test
