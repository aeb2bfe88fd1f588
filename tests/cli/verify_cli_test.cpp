// `hypotrack info` and `hypotrack verify` as a user runs them: the device survey, and the
// agreement figures of a small random batch (Vulkan on lavapipe against Embree).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "cli/cli_fixture.hpp"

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
}

TEST_F(VerifyCli, SmallBatchMeetsTheAgreementTargets) {
  const auto info = run_json("info --json");
  if (!info["vulkan"]["available"].get<bool>()) GTEST_SKIP() << "no Vulkan device";
  const auto j = run_json("verify --batch 6 --views 2 --width 96 --height 72 --seed 7 --json");
  for (const char* key : {"device", "pixels", "label_agreement", "boundary_only", "depth_max_rel_err",
                          "hist_exact_fraction", "bc_max_abs_diff", "silhouette_max_abs_diff"})
    EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_EQ(j["backend"], "vulkan");
  EXPECT_EQ(j["pixels"].get<long>(), 6L * 2 * 96 * 72);
  EXPECT_GE(j["label_agreement"].get<double>(), 0.999);
  EXPECT_TRUE(j["boundary_only"].get<bool>());
  EXPECT_LE(j["depth_max_rel_err"].get<double>(), 1e-4);
  EXPECT_LE(j["bc_max_abs_diff"].get<double>(), 1e-5);
}

TEST_F(VerifyCli, BadOptionsFailWithOneLine) {
  EXPECT_THAT(expect_failure("verify --batch 0 --json"), HasSubstr("batch"));
  expect_failure("verify --bvh /no/such.bvh");
}

}  // namespace
}  // namespace hypotrack
