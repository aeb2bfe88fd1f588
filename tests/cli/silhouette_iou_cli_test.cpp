// hypotrack silhouette-iou as a user runs it: a track folder of the true poses of a synthetic walk
// scored with --json and pictures; bad input refused with one line and no pictures folder left.
#include <gtest/gtest.h>

#include "../track/synthetic_sequence.hpp"
#include "cli_fixture.hpp"

namespace hypotrack::cli_test {
namespace {

class SilhouetteIouCli : public CliTest {};

TEST_F(SilhouetteIouCli, ScoresATrackFolderAndRefusesBadInput) {
  const auto seq = track_test::make_synthetic_sequence(dir_ / "seq", 2, 3);
  const auto track = dir_ / "track";
  std::filesystem::create_directories(track);
  std::filesystem::copy_file(seq.truth, track / "motion.bvh");
  {
    std::ofstream jsonl(track / "frames.jsonl");
    for (int k = 0; k < seq.frames; ++k) jsonl << "{\"frame\": " << seq.empty_frames + k << "}\n";
  }
  const std::string inputs = fmt::format("--video {} {} --calib {}", quoted(seq.videos[0]), quoted(seq.videos[1]), quoted(seq.calib));
  const auto pictures = dir_ / "pictures";
  const auto r = run(fmt::format("silhouette-iou --track {} {} --work-size 160x120 --pictures {} --json", quoted(track), inputs,
                                 quoted(pictures)));
  ASSERT_EQ(r.rc, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["method"], "median");
  EXPECT_EQ(j["frames"].size(), 3u);
  ASSERT_EQ(j["views"].size(), 2u);
  for (const auto& v : j["views"]) {
    EXPECT_GT(v["min"].get<double>(), 0.8) << v["name"];
    EXPECT_EQ(v["iou"].size(), 3u);
  }
  EXPECT_EQ(j["below_threshold"], 0);
  EXPECT_TRUE(std::filesystem::exists(pictures / "cam1" / fmt::format("{:06}.png", seq.empty_frames)));
  const auto human = run(fmt::format("silhouette-iou --track {} {} --method mog2", quoted(track), inputs));
  ASSERT_EQ(human.rc, 0) << human.err;
  EXPECT_NE(human.out.find("all views: min"), std::string::npos) << human.out;

  // An existing pictures folder, a folder that is no track, an unknown method: one line each.
  const auto again = run(fmt::format("silhouette-iou --track {} {} --pictures {}", quoted(track), inputs, quoted(pictures)));
  EXPECT_NE(again.rc, 0);
  EXPECT_NE(again.err.find("exists already"), std::string::npos) << again.err;
  const auto other = dir_ / "other";
  for (const std::string& bad : {fmt::format("--track {} {} --pictures {}", quoted(seq.dir), inputs, quoted(other)),
                                 fmt::format("--track {} {} --method ours --pictures {}", quoted(track), inputs, quoted(other))}) {
    const auto b = run("silhouette-iou " + bad);
    EXPECT_NE(b.rc, 0) << bad;
    EXPECT_EQ(std::count(b.err.begin(), b.err.end(), '\n'), 1) << b.err;
    EXPECT_FALSE(std::filesystem::exists(other)) << bad;
  }
}

}  // namespace
}  // namespace hypotrack::cli_test
