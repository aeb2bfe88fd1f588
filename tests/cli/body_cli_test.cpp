// `hypotrack body`: the body built on each committed skeleton, and one-line mapping errors.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "cli/cli_fixture.hpp"

namespace hypotrack {
namespace {

using ::testing::HasSubstr;

class BodyCli : public cli_test::CliTest {};

TEST_F(BodyCli, EveryCommittedSkeletonGetsAFullBody) {
  const std::pair<const char*, const char*> samples[] = {{"cmu_01_01_forward_jumps.bvh", "cgspeed"},
                                                          {"cmu_131_01_start_walk_stop.bvh", "3dsmax"},
                                                          {"cmu_60_12_salsa_lead_scaled.bvh", "secondlife"},
                                                          {"cmu_02_01_walk_iclone.bvh", "ccbase"}};
  for (auto [file, family] : samples) {
    SCOPED_TRACE(file);
    const auto j = run_json("body " + quoted(sample(file)) + " --frame 0 --json");
    EXPECT_EQ(j["family"], family);
    EXPECT_EQ(j["parts"].size(), 15u);
    EXPECT_EQ(j["markers"].size(), 15u);
    EXPECT_EQ(j["roberts22_dofs"].get<int>(), 22);
    int regions = 0;
    for (const auto& part : j["parts"]) regions += part["regions"].get<int>();
    EXPECT_EQ(j["atomic_regions"].get<int>(), regions);
  }
}

TEST_F(BodyCli, AMappingForAnotherSkeletonFailsNamingFileAndLine) {
  const std::string mapping = (std::filesystem::path(HYPOTRACK_DATA_DIR) / "body" / "cgspeed.yaml").string();
  const auto err = expect_failure("body " + quoted(sample("cmu_02_01_walk_iclone.bvh")) + " --mapping " +
                                  quoted(mapping));
  EXPECT_THAT(err, HasSubstr("cgspeed.yaml:"));
  EXPECT_THAT(err, HasSubstr("no joint 'Hips'"));
}

}  // namespace
}  // namespace hypotrack
