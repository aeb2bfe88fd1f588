// `hypotrack observe` and `hypotrack profile` as a user runs them: outputs, JSON, refusals.
#include <gmock/gmock.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "cli/cli_fixture.hpp"

namespace hypotrack::cli_test {
namespace {

using ::testing::HasSubstr;
namespace fs = std::filesystem;

class ObserveCli : public CliTest {
protected:
  // 12 frames of a red square crossing a textured background, as an MJPG AVI.
  fs::path make_video() const {
    const fs::path video = dir_ / "walk.avi";
    cv::VideoWriter out(video.string(), cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 10.0, {96, 64});
    cv::Mat small(8, 12, CV_8UC3), background;
    cv::RNG rng(5);
    rng.fill(small, cv::RNG::UNIFORM, cv::Scalar::all(60), cv::Scalar::all(200));
    cv::resize(small, background, {96, 64}, 0, 0, cv::INTER_LINEAR);
    for (int i = 0; i < 12; ++i) {
      cv::Mat f = background.clone();
      cv::rectangle(f, cv::Rect(5 + 6 * i, 20, 14, 24), cv::Scalar(20, 20, 220), cv::FILLED);
      out.write(f);
    }
    return video;
  }
};

TEST_F(ObserveCli, WritesEveryImageAndASummary) {
  const fs::path video = make_video(), out = dir_ / "obs";
  const auto json = run_json("observe --video " + quoted(video) + " --frames 2:10:2 --work-size 48x32 --init-frames 12 "
                             "--mog2 --out " + quoted(out) + " --json");
  EXPECT_EQ(json["frames"], 4);
  EXPECT_EQ(json["work_size"], nlohmann::json::array({48, 32}));
  EXPECT_GT(json["ms_per_frame"].get<double>(), 0.0);
  EXPECT_TRUE(json["stages_ms"].contains("background_and_foreground"));
  EXPECT_TRUE(json.contains("mog2"));
  for (const char* name : {"000002.png", "000004.png", "000006.png", "000008.png"}) {
    const cv::Mat fg = cv::imread((out / "foreground" / name).string(), cv::IMREAD_UNCHANGED);
    ASSERT_EQ(fg.size(), cv::Size(48, 32)) << name;
    EXPECT_EQ(fg.type(), CV_8U);
    EXPECT_EQ(cv::imread((out / "mask" / name).string(), cv::IMREAD_UNCHANGED).type(), CV_8U);
    EXPECT_EQ(cv::imread((out / "edges" / name).string(), cv::IMREAD_UNCHANGED).type(), CV_8U);
    EXPECT_EQ(cv::imread((out / "bins" / name).string(), cv::IMREAD_UNCHANGED).type(), CV_16U);
  }
  EXPECT_FALSE(fs::exists(out / "foreground" / "000003.png"));
  // The square (median background: it never stays) is foreground in frame 4: x = 29..42 of 96.
  const cv::Mat mask = cv::imread((out / "mask" / "000004.png").string(), cv::IMREAD_UNCHANGED);
  EXPECT_EQ(mask.at<std::uint8_t>(16, 17), 255);
  EXPECT_EQ(mask.at<std::uint8_t>(3, 45), 0);
  const auto summary = nlohmann::json::parse(slurp(out / "summary.json"));
  EXPECT_EQ(summary["per_frame"].size(), 4u);
}

TEST_F(ObserveCli, RefusesBadInputWithOneLine) {
  const fs::path video = make_video(), out = dir_ / "obs";
  EXPECT_THAT(expect_failure("observe --video " + quoted(dir_ / "missing.mp4") + " --out " + quoted(out), out),
              HasSubstr("missing.mp4: no such file"));
  const fs::path text = write("notes.avi", "not a video\n");
  EXPECT_THAT(expect_failure("observe --video " + quoted(text) + " --out " + quoted(out), out),
              HasSubstr("cannot open as a video"));
  EXPECT_THAT(expect_failure("observe --video " + quoted(video) + " --frames 5 --out " + quoted(out), out),
              HasSubstr("--frames '5'"));
  EXPECT_THAT(expect_failure("observe --video " + quoted(video) + " --work-size 200x100 --out " + quoted(out), out),
              HasSubstr("larger than camera"));
  EXPECT_THAT(expect_failure("observe --video " + quoted(video) + " --frames 50:60 --out " + quoted(out), out),
              HasSubstr("no frames in the range"));
}

// Fig. 8's mode: synth's video and true poses through the appearance model, one group count per frame.
// --out is never a folder observe did not write; --force replaces an earlier observe output
// whole (no file of the earlier run is left, nothing beside it).
TEST_F(ObserveCli, ReplacesOnlyItsOwnOutputAndOnlyWithForce) {
  const fs::path video = make_video(), out = dir_ / "obs";
  const std::string base = "observe --video " + quoted(video) + " --init-frames 4 --out " + quoted(out);
  write("obs/keep.txt", "mine\n");
  EXPECT_THAT(expect_failure(base + " --force"), HasSubstr("holds files hypotrack observe did not write"));
  EXPECT_EQ(slurp(out / "keep.txt"), "mine\n");
  fs::remove_all(out);
  run_json(base + " --frames 0:6 --json");
  EXPECT_TRUE(fs::exists(out / "mask" / "000005.png"));
  EXPECT_THAT(expect_failure(base), HasSubstr("an earlier hypotrack observe output; --force replaces it"));
  run_json(base + " --frames 0:4 --force --json");
  EXPECT_TRUE(fs::exists(out / "mask" / "000003.png"));
  EXPECT_FALSE(fs::exists(out / "mask" / "000005.png"));
  for (const auto& e : fs::directory_iterator(dir_))
    EXPECT_EQ(e.path().filename().string().find(".obs.tmp"), std::string::npos) << "left behind: " << e.path();
}

TEST_F(ObserveCli, AppearanceFromTheTruePosesReportsGroupsPerFrame) {
  const fs::path scene = dir_ / "scene", out = dir_ / "obs", plot = dir_ / "groups.png";
  const std::string image = std::string(HYPOTRACK_DATA_DIR) + "/frames/pose2sim_cam01_f030.jpg";
  run_json("synth --bvh " + quoted(sample("cmu_131_01_start_walk_stop.bvh")) + " --frames 300:308 --cameras 1 "
           "--size 160x120 --background " + quoted(image) + " --empty-frames 4 --out " + quoted(scene) + " --json");
  const std::string base = "observe --video " + quoted(scene / "cam1.mp4") + " --calib " + quoted(scene / "calib.yaml") +
                           " --init mean --init-frames 4 --out " + quoted(out);
  const auto json = run_json(base + " --appearance " + quoted(scene / "truth.bvh") + " --appearance-start 4 --groups-plot " +
                             quoted(plot) + " --json");
  ASSERT_TRUE(json.contains("appearance"));
  EXPECT_GE(json["appearance"]["min_groups"].get<int>(), 1);
  const auto summary = nlohmann::json::parse(slurp(out / "summary.json"));
  ASSERT_EQ(summary["per_frame"].size(), 12u);
  for (const auto& record : summary["per_frame"])
    if (record["frame"].get<int>() < 4) EXPECT_FALSE(record.contains("appearance"));
    else EXPECT_GE(record["appearance"]["groups"].get<int>(), 1);
  EXPECT_EQ(cv::imread(plot.string()).type(), CV_8UC3);
  const fs::path none = dir_ / "none";
  EXPECT_THAT(expect_failure("observe --video " + quoted(scene / "cam1.mp4") + " --groups-plot " + quoted(plot) +
                             " --out " + quoted(none), none),
              HasSubstr("--groups-plot needs --appearance"));
}

TEST_F(ObserveCli, ProfileFindsThePoseAndRefusesBadDofs) {
  const fs::path plot = dir_ / "profile.png";
  const auto json = run_json("profile --bvh " + quoted(sample("cmu_131_01_start_walk_stop.bvh")) +
                             " --frame 300 --dof RightElbow.hinge --range 30 --steps 7 --width 96 --height 72 --plot " +
                             quoted(plot) + " --json");
  ASSERT_EQ(json["runs"].size(), 1u);
  const auto& samples = json["runs"][0]["samples"];
  ASSERT_EQ(samples.size(), 7u);
  double best = -1e300, best_offset = 99;
  for (const auto& s : samples)
    if (s["log_likelihood"].get<double>() > best) best = s["log_likelihood"], best_offset = s["RightElbow.hinge"];
  EXPECT_EQ(best_offset, 0.0);
  EXPECT_EQ(cv::imread(plot.string()).cols, 640);
  const fs::path bvh = sample("cmu_131_01_start_walk_stop.bvh");
  EXPECT_THAT(expect_failure("profile --bvh " + quoted(bvh) + " --dof Nose.hinge"), HasSubstr("no DOF 'Nose.hinge'"));
  EXPECT_THAT(expect_failure("profile --bvh " + quoted(bvh) + " --dof RightElbow.hinge --groups 5,x"),
              HasSubstr("--groups '5,x'"));
  const fs::path config = write("bad.yaml", "edge_wieght: 1\n");
  EXPECT_THAT(expect_failure("profile --bvh " + quoted(bvh) + " --dof RightElbow.hinge --config " + quoted(config)),
              HasSubstr("unknown key 'edge_wieght'"));
}

}  // namespace
}  // namespace hypotrack::cli_test
