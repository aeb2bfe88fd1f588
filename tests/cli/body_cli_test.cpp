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

// --print-mapping prints the text the default body is built from: a built-in family's file as
// it is in data/body/, and for any other skeleton the automatic mapping, which --mapping takes back.
TEST_F(BodyCli, PrintsTheMappingToSaveAndEdit) {
  const auto cgspeed = run("body " + quoted(sample("cmu_01_01_forward_jumps.bvh")) + " --print-mapping");
  ASSERT_EQ(cgspeed.rc, 0) << cgspeed.err;
  EXPECT_EQ(cgspeed.out, cli_test::slurp(std::filesystem::path(HYPOTRACK_DATA_DIR) / "body" / "cgspeed.yaml"));

  const std::filesystem::path bvh = std::filesystem::path(HYPOTRACK_SHARED_DATA) / "mocap" / "bandai" / "dataset-1_bye_normal_001.bvh";
  if (!std::filesystem::exists(bvh)) GTEST_SKIP() << bvh << " is absent";
  const auto text = run("body " + quoted(bvh) + " --print-mapping");
  ASSERT_EQ(text.rc, 0) << text.err;
  EXPECT_THAT(text.out, HasSubstr("family: auto\n"));
  const auto automatic = run_json("body " + quoted(bvh) + " --json");
  EXPECT_EQ(automatic["family"], "auto");
  EXPECT_EQ(automatic["mapping"], "automatic");
  EXPECT_EQ(automatic["roberts22_dofs"].get<int>(), 22);
  const auto saved = write("auto.yaml", text.out);
  const auto edited = run_json("body " + quoted(bvh) + " --mapping " + quoted(saved) + " --json");
  EXPECT_EQ(edited["markers"], automatic["markers"]);
  EXPECT_EQ(edited["parts"], automatic["parts"]);
}

}  // namespace
}  // namespace hypotrack
