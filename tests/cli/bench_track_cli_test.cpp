// hypotrack bench --track as a user runs it: a tiny synthetic walk tracked in memory, the speed and
// where a frame's time goes reported in JSON; bad settings refused with one line.
#include <gtest/gtest.h>

#include "cli_fixture.hpp"

namespace hypotrack::cli_test {
namespace {

class BenchTrackCli : public CliTest {};

TEST_F(BenchTrackCli, ReportsSpeedAndStagesPerViewCount) {
  const auto r = run("bench --track --track-views 2 1 --track-size 160x120 --track-work-size 80x60 --track-frames 3 "
                     "--track-backend embree --json");
  ASSERT_EQ(r.rc, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["track"].size(), 2u);
  EXPECT_EQ(j["track"][0]["views"], 2);
  EXPECT_EQ(j["track"][1]["views"], 1);
  for (const auto& t : j["track"]) {
    EXPECT_EQ(t["frames_searched"], 2);
    EXPECT_EQ(t["work_size"], nlohmann::json::array({80, 60}));
    EXPECT_GT(t["frames_per_second"].get<double>(), 0.0);
    EXPECT_GT(t["hypotheses_per_second"].get<double>(), 0.0);
    EXPECT_GT(t["rendered_per_frame"].get<double>(), 0.0);
    EXPECT_LE(t["rendered_per_frame"].get<double>(), t["hypotheses_per_frame"].get<double>());
    EXPECT_GE(t["lost_frames"].get<int>(), 0);
    EXPECT_LE(t["lost_frames"].get<int>(), 2);
    const auto& ms = t["ms_per_frame"];
    EXPECT_GT(ms["rendering"].get<double>(), 0.0);
    EXPECT_GT(ms["observation"].get<double>(), 0.0);
    // track's default keypoint cue: MoveNet in every view and frame, its own stage.
    EXPECT_EQ(t["keypoints"], "detect");
    EXPECT_GT(ms["keypoints"].get<double>(), 0.0);
    // The stages add up to the frame's time (other: scoring the estimate, lost-view checks).
    EXPECT_NEAR(ms["keypoints"].get<double>() + ms["observation"].get<double>() + ms["rendering"].get<double>() +
                    ms["host_search"].get<double>() + ms["appearance"].get<double>() + ms["other"].get<double>(),
                ms["total"].get<double>(), 1e-6);
    EXPECT_GE(ms["other"].get<double>(), 0.0);
    EXPECT_LT(t["mpjpe_mm"].get<double>(), 150.0) << "the timed search tracks the walk";
    EXPECT_GT(t["peak_rss_mib"].get<double>(), 0.0);
  }
  EXPECT_TRUE(j["machine"].contains("cores"));
  // Human output: a table; without the keypoint cue its stage is 0.
  const auto human = run("bench --track --track-views 1 --track-size 160x120 --track-work-size 80x60 --track-frames 2 "
                         "--track-backend embree --track-keypoints none");
  ASSERT_EQ(human.rc, 0) << human.err;
  EXPECT_NE(human.out.find("frames/s"), std::string::npos) << human.out;
  EXPECT_NE(human.out.find("kp ms"), std::string::npos) << human.out;
  EXPECT_NE(human.out.find("lost"), std::string::npos) << human.out;
  const auto none = run("bench --track --track-views 1 --track-size 160x120 --track-work-size 80x60 --track-frames 2 "
                        "--track-backend embree --track-keypoints none --json");
  ASSERT_EQ(none.rc, 0) << none.err;
  EXPECT_EQ(nlohmann::json::parse(none.out)["track"][0]["ms_per_frame"]["keypoints"], 0.0);
}

TEST_F(BenchTrackCli, BadSettingsAreRefused) {
  for (const char* bad : {"--track-frames 1", "--track-size 8x8", "--track-views 0", "--track-backend metal",
                          "--track-optimizer-options '{oops'", "--track-keypoints some/folder", "--track-keypoint-model medium"}) {
    const auto r = run(std::string("bench --track --track-size 160x120 ") + bad);
    EXPECT_NE(r.rc, 0) << bad;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << bad << ": " << r.err;
  }
}

}  // namespace
}  // namespace hypotrack::cli_test
