// `hypotrack synth` run as a user would: the output folder's contract and one-line errors.
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "cli/cli_fixture.hpp"

namespace hypotrack {
namespace {

namespace fs = std::filesystem;

class SynthCli : public cli_test::CliTest {};

TEST_F(SynthCli, WritesVideosTruthAndMasks) {
  const fs::path out = dir_ / "scene";
  const std::string image = std::string(HYPOTRACK_DATA_DIR) + "/frames/pose2sim_cam01_f030.jpg";
  const auto json = run_json("synth --bvh " + quoted(sample("cmu_131_01_start_walk_stop.bvh")) +
                             " --frames 300:303 --cameras 3 --size 96x72 --background " + quoted(image) + " --out " +
                             quoted(out) + " --seed 3 --json");
  EXPECT_EQ(json["family"], "3dsmax");
  EXPECT_EQ(json["frames"], 3);
  EXPECT_EQ(json["cameras"], 3);
  EXPECT_GT(json["frames_per_second"].get<double>(), 0.0);
  for (const char* f : {"cam1.mp4", "cam2.mp4", "cam3.mp4", "calib.yaml", "truth.bvh", "markers.jsonl", "subject.json", "summary.json"})
    EXPECT_TRUE(fs::exists(out / f)) << f;
  const cv::Mat mask = cv::imread((out / "masks" / "cam2" / "000001.png").string(), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(mask.type(), CV_8U);
  EXPECT_GT(cv::countNonZero(mask), 100);   // the person is in view
  const auto summary = nlohmann::json::parse(cli_test::slurp(out / "summary.json"));
  EXPECT_EQ(summary["frames"], 3);
  EXPECT_EQ(summary["source_frames"]["start"], 300);
  const auto line = cli_test::slurp(out / "markers.jsonl");
  const auto first = nlohmann::json::parse(line.substr(0, line.find('\n')));
  EXPECT_EQ(first["frame"], 0);
  EXPECT_EQ(first["markers"].size(), 15u);
}

TEST_F(SynthCli, BadInputIsAOneLineErrorWithoutOutput) {
  const fs::path out = dir_ / "scene";
  const std::string bvh = quoted(sample("cmu_131_01_start_walk_stop.bvh"));
  EXPECT_NE(expect_failure("synth --bvh " + bvh + " --frames 5:2 --out " + quoted(out), out).find("--frames"), std::string::npos);
  EXPECT_NE(expect_failure("synth --bvh " + bvh + " --frames 0:2 --size 10 --out " + quoted(out), out).find("--size"), std::string::npos);
  expect_failure("synth --bvh " + bvh + " --frames 0:2 --background /no/such.png --out " + quoted(out), out);
}

// A skeleton no built-in mapping knows (Bandai Namco, CC BY-NC: read from ../shared only) gets the
// automatic body and retarget mappings: synth renders it, track follows it from its truth, eval
// scores it.
TEST_F(SynthCli, AnAutomaticFamilySynthesisesTracksAndEvaluates) {
  const fs::path bvh = fs::path(HYPOTRACK_SHARED_DATA) / "mocap" / "bandai" / "dataset-1_kick_normal_001.bvh";
  if (!fs::exists(bvh)) GTEST_SKIP() << bvh << " is absent";
  const fs::path scene = dir_ / "scene", tracked = dir_ / "tracked";
  const auto synth = run_json("synth --bvh " + quoted(bvh) + " --frames 0:3 --cameras 2 --size 160x120 --empty-frames 4 --seed 2 --out " +
                              quoted(scene) + " --json");
  EXPECT_EQ(synth["family"], "auto");
  const auto track = run("track --video " + quoted(scene / "cam1.mp4") + " " + quoted(scene / "cam2.mp4") + " --calib " +
                         quoted(scene / "calib.yaml") + " --init-bvh " + quoted(scene / "truth.bvh") +
                         ":4 --frames 4:7 --empty-frames 4 --backend embree --keypoints none --work-size 80x60 --optimizer c2f "
                         "--optimizer-options '{\"samples_per_dof\":2,\"beam\":1,\"gradient_iterations\":1}' --no-overlays --out " +
                         quoted(tracked));
  ASSERT_EQ(track.rc, 0) << track.err;
  const auto eval = run_json("eval --truth " + quoted(scene) + " --estimate " + quoted(tracked) + " --json");
  EXPECT_EQ(eval["frames"], 3);
  EXPECT_LT(eval["mpjpe_mm"].get<double>(), 100.0);
}

}  // namespace
}  // namespace hypotrack
