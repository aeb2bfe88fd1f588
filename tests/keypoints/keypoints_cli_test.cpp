// `hypotrack keypoints` end to end on the committed 8-frame athlete clip (two views of the same
// video): the OpenPose JSON files of the range's frames, summary.json, the overlays.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <opencv2/videoio.hpp>
#include <string>
#include <thread>
#include <algorithm>

#include "cli/cli_fixture.hpp"
#include "hypotrack/keypoints/keypoints.hpp"

namespace hypotrack {
namespace {
namespace fs = std::filesystem;

class KeypointsCli : public cli_test::CliTest {
protected:
  const std::string clip = (fs::path(HYPOTRACK_DATA_DIR) / "frames/pose2sim_cam01_athlete.mp4").string();
};

TEST_F(KeypointsCli, WritesEveryViewAndFrameOfTheRange) {
  const fs::path out = dir_ / "out";
  const nlohmann::json printed =
      run_json("keypoints --video " + clip + " " + clip + " --out " + out.string() + " --frames 0:6:2 --overlay --json");
  const nlohmann::json summary = nlohmann::json::parse(cli_test::slurp(out / "summary.json"));
  EXPECT_EQ(printed, summary);
  EXPECT_EQ(summary["model"], "thunder");
  EXPECT_EQ(summary["backend"], "tfjs-wasm");
  EXPECT_EQ(summary["views"], 2);
  EXPECT_EQ(summary["frames"], 3);
  EXPECT_EQ(summary["view_frames"], 6);
  EXPECT_GT(summary["ms_per_view_frame"].get<double>(), 0.0);
  ASSERT_EQ(summary["mean_confidence"].size(), 17u);
  for (const std::string_view name : coco_keypoint_names()) {
    const double c = summary["mean_confidence"][std::string(name)].get<double>();
    EXPECT_TRUE(c >= 0.0 && c <= 1.0) << name;
  }
  EXPECT_GT(summary["mean_confidence"]["left_hip"].get<double>(), 0.3);
  for (int view = 1; view <= 2; ++view) {
    for (int frame = 0; frame < 8; ++frame) {
      const fs::path file = openpose_json_path(out, view, frame);
      ASSERT_EQ(fs::exists(file), frame % 2 == 0 && frame < 6) << file;
      if (!fs::exists(file)) continue;
      const nlohmann::json doc = nlohmann::json::parse(cli_test::slurp(file));
      ASSERT_EQ(doc["people"].size(), 1u);
      const auto& values = doc["people"][0]["pose_keypoints_2d"];
      ASSERT_EQ(values.size(), 51u);
      if (frame == 0) {
        // The left hip where it is in the still of the same frame (detector_test.cpp), 6% of his height.
        const double x = values[3 * 11].get<double>(), y = values[3 * 11 + 1].get<double>();
        EXPECT_LT(std::hypot(x - 125.0, y - 185.0), 0.06 * 326.0) << x << ", " << y;
      }
    }
    cv::VideoCapture overlay((out / ("overlay_cam" + std::to_string(view) + ".mp4")).string());
    ASSERT_TRUE(overlay.isOpened());
    EXPECT_EQ(overlay.get(cv::CAP_PROP_FRAME_COUNT), 3);
  }
}

// One view on two cores goes as two runs of frames side by side; the first run's keypoints are
// the single pass's (--overlay keeps one run), and every frame of the second is written.
TEST_F(KeypointsCli, OneViewGoesAsRunsOfFramesSideBySide) {
  const fs::path one = dir_ / "one", runs = dir_ / "runs";
  const nlohmann::json single = run_json("keypoints --video " + clip + " --out " + one.string() + " --frames 0:8 --model lightning --overlay --json");
  const nlohmann::json split = run_json("keypoints --video " + clip + " --out " + runs.string() + " --frames 0:8 --model lightning --json");
  EXPECT_EQ(single["chains"], 1);
  const int expected = std::clamp(static_cast<int>(std::thread::hardware_concurrency()), 1, 2);
  ASSERT_EQ(split["chains"], expected);
  EXPECT_EQ(split["processes"], expected);
  EXPECT_EQ(split["frames"], 8);
  EXPECT_EQ(split["view_frames"], 8);
  const int first_run = 8 / expected;
  for (int frame = 0; frame < 8; ++frame) {
    const nlohmann::json a = nlohmann::json::parse(cli_test::slurp(openpose_json_path(one, 1, frame)));
    const nlohmann::json b = nlohmann::json::parse(cli_test::slurp(openpose_json_path(runs, 1, frame)));
    ASSERT_EQ(b["people"].size(), 1u) << frame;
    if (frame < first_run) {
      EXPECT_EQ(a, b) << frame;
    }
  }
}

TEST_F(KeypointsCli, LightningAndTheTextSummary) {
  const auto r = run("keypoints --video " + clip + " --out " + (dir_ / "out").string() + " --frames 0:1 --model lightning");
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_NE(r.out.find("by MoveNet lightning (tfjs-wasm)"), std::string::npos) << r.out;
  EXPECT_NE(r.err.find("keypoints ["), std::string::npos) << r.err;   // the progress line
  EXPECT_EQ(nlohmann::json::parse(cli_test::slurp(dir_ / "out/summary.json"))["model"], "lightning");
}

}  // namespace
}  // namespace hypotrack
