// `hypotrack info` and `hypotrack verify` as a user runs them: the device survey, and the
// agreement figures of a small random batch (Vulkan on lavapipe against Embree).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "cli/cli_fixture.hpp"
#include "scoped_env.hpp"

namespace hypotrack {
namespace {

using ::testing::HasSubstr;

class VerifyCli : public cli_test::CliTest {};

TEST_F(VerifyCli, InfoExplainsEveryDevice) {
  const auto j = run_json("info --json");
  EXPECT_FALSE(j["embree"]["version"].get<std::string>().empty());
  if (!j["vulkan"]["available"].get<bool>()) GTEST_SKIP() << "no Vulkan device: " << j["vulkan"]["error"];
  ASSERT_FALSE(j["vulkan"]["devices"].empty());
  for (const auto& d : j["vulkan"]["devices"]) EXPECT_FALSE(d["reason"].get<std::string>().empty()) << d;
  // What renderer "auto" uses, and why: a GPU runs Vulkan; a CPU device (or none) Embree unless
  // a calibration says otherwise.
  const auto& chosen_auto = j["auto"];
  EXPECT_EQ(j["auto_backend"], chosen_auto["backend"]);
  EXPECT_FALSE(chosen_auto["reason"].get<std::string>().empty());
  if (chosen_auto["device_type"] != "cpu" && chosen_auto["device_type"] != "") {
    EXPECT_EQ(chosen_auto["backend"], "vulkan") << chosen_auto;
  } else if (!chosen_auto.contains("calibration")) {
    EXPECT_EQ(chosen_auto["backend"], "embree") << chosen_auto;
  }
  EXPECT_THAT(expect_failure("info --device no-such-device"), HasSubstr("no-such-device"));
}

TEST_F(VerifyCli, SmallBatchIsBitIdenticalOnBothPaths) {
  const auto info = run_json("info --json");
  if (!info["vulkan"]["available"].get<bool>()) GTEST_SKIP() << "no Vulkan device";
  const auto j = run_json("verify --batch 6 --views 2 --width 96 --height 72 --seed 7 --json");
  EXPECT_EQ(j["backend"], "vulkan");
  EXPECT_EQ(j["rule"], "strict");
  EXPECT_EQ(j["path"], "both");
  EXPECT_TRUE(j["meets_targets"].get<bool>());
  const auto& full = j["full"];
  EXPECT_EQ(full["pixels"].get<long>(), 6L * 2 * 96 * 72);
  EXPECT_EQ(full["disagreeing_pixels"].get<long>(), 0);
  EXPECT_EQ(full["depth_differing_pixels"].get<long>(), 0);
  EXPECT_EQ(full["hist_exact_fraction"].get<double>(), 1.0);
  EXPECT_TRUE(full["group_pixels_exact"].get<bool>());
  EXPECT_EQ(full["silhouette_max_abs_diff"].get<long>(), 0);
  EXPECT_LE(full["bc_max_abs_diff_all"].get<double>(), 1e-6);
  const auto& scores = j["scores"];
  EXPECT_EQ(scores["items"].get<long>(), 12);
  EXPECT_EQ(scores["silhouette_max_abs_diff"].get<long>(), 0);
  EXPECT_EQ(scores["group_pixels_max_abs_diff"].get<long>(), 0);
  EXPECT_LE(scores["bc_max_abs_diff_all"].get<double>(), 1e-6);
  EXPECT_TRUE(j.contains("reference_ms") && j.contains("test_ms"));
}

TEST_F(VerifyCli, PathAndRuleAreReported) {
  const auto info = run_json("info --json");
  if (!info["vulkan"]["available"].get<bool>()) GTEST_SKIP() << "no Vulkan device";
  const auto j = run_json("verify --batch 2 --width 64 --height 48 --path scores --tolerant --reference naive --json");
  EXPECT_EQ(j["rule"], "tolerant");
  EXPECT_EQ(j["path"], "scores");
  EXPECT_EQ(j["reference"], "naive");
  EXPECT_FALSE(j.contains("full"));
  EXPECT_EQ(j["scores"]["items"].get<long>(), 2);
  EXPECT_TRUE(j["meets_targets"].get<bool>());
}

// verify says where the Vulkan reductions ran: the host on a CPU device, the kernel on a GPU, and
// HYPOTRACK_VULKAN_REDUCE=kernel checks the kernel's own on a CPU device too.
TEST_F(VerifyCli, ReportsWhereTheReductionsRan) {
  const auto info = run_json("info --json");
  if (!info["vulkan"]["available"].get<bool>()) GTEST_SKIP() << "no Vulkan device";
  std::string type;
  for (const auto& d : info["vulkan"]["devices"])
    if (d["chosen"].get<bool>()) type = d["type"].get<std::string>();
  const std::string args = "verify --batch 3 --views 2 --width 80 --height 60 --seed 3 --json";
  const auto automatic = run_json(args);
  EXPECT_EQ(automatic["reductions"], type == "cpu" ? "host" : "kernel");
  EXPECT_TRUE(automatic["meets_targets"].get<bool>());
  const auto kernel = [&] {
    const test::ScopedEnv env("HYPOTRACK_VULKAN_REDUCE", "kernel");
    return run_json(args);
  }();
  EXPECT_EQ(kernel["reductions"], "kernel");
  EXPECT_TRUE(kernel["meets_targets"].get<bool>());
  EXPECT_EQ(kernel["full"]["disagreeing_pixels"].get<long>(), 0);
}

TEST_F(VerifyCli, BadOptionsFailWithOneLine) {
  EXPECT_THAT(expect_failure("verify --batch 0 --json"), HasSubstr("batch"));
  EXPECT_THAT(expect_failure("verify --path labels"), HasSubstr("--path"));
  // 16 views at the largest size need about 8 GiB of images before any result: refused up front.
  EXPECT_THAT(expect_failure("verify --views 16 --width 8192 --height 8192 --memory-budget 4096"),
              HasSubstr("memory budget"));
  expect_failure("verify --bvh /no/such.bvh");
}

}  // namespace
}  // namespace hypotrack
