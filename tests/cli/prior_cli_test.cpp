// `hypotrack prior learn`: the PCA walking prior from the committed CMU walk, and one-line errors
// with no file left behind.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "cli/cli_fixture.hpp"

namespace hypotrack {
namespace {

using ::testing::HasSubstr;

class PriorCli : public cli_test::CliTest {};

TEST_F(PriorCli, LearnsTheWalkingPrior) {
  const auto out = dir_ / "walk.yaml";
  const auto j = run_json("prior learn " + quoted(sample("cmu_131_01_start_walk_stop.bvh")) + " --frames 100:800 --out " +
                          quoted(out) + " --json");
  EXPECT_EQ(j["family"], "3dsmax");
  EXPECT_EQ(j["dofs"].size(), 16u);
  EXPECT_EQ(j["training_frames"], 175);
  EXPECT_GE(j["components"].get<int>(), 2);
  EXPECT_TRUE(std::filesystem::exists(out));
  EXPECT_THAT(cli_test::slurp(out), HasSubstr("type: pca"));
  const auto text = run("prior learn " + quoted(sample("cmu_131_01_start_walk_stop.bvh")) + " --out " + quoted(out));
  EXPECT_EQ(text.rc, 0) << text.err;
  EXPECT_THAT(text.out, HasSubstr("PCA prior, family 3dsmax, 16 DOFs"));
}

TEST_F(PriorCli, BadInputFailsInOneLineWithoutOutput) {
  const auto out = dir_ / "prior.yaml";
  EXPECT_THAT(expect_failure("prior learn " + quoted(sample("cmu_131_01_start_walk_stop.bvh")) + " " +
                                 quoted(sample("cmu_01_01_forward_jumps.bvh")) + " --out " + quoted(out),
                             out),
              HasSubstr("is a 'cgspeed' skeleton"));
  EXPECT_THAT(expect_failure("prior learn " + quoted(sample("cmu_131_01_start_walk_stop.bvh")) + " --frames 5:x --out " +
                                 quoted(out),
                             out),
              HasSubstr("--frames '5:x'"));
  EXPECT_THAT(expect_failure("prior learn " + quoted(dir_ / "missing.bvh") + " --out " + quoted(out), out),
              HasSubstr("missing.bvh"));
}

}  // namespace
}  // namespace hypotrack
