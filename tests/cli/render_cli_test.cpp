// `hypotrack render` run as a user would: the real binary, images on disk, JSON on stdout.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>

#include "cli/cli_fixture.hpp"

namespace hypotrack {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

class RenderCli : public cli_test::CliTest {
protected:
  static std::string motion() { return quoted(sample("cmu_131_01_start_walk_stop.bvh")); }
};

TEST_F(RenderCli, WritesLabelDepthAndOverlayImages) {
  const fs::path images = dir_ / "out";
  const std::string image = std::string(HYPOTRACK_DATA_DIR) + "/frames/pose2sim_cam01_f030.jpg";
  const auto json = run_json("render --bvh " + motion() + " --frame 650 --width 160 --height 120 --out " +
                             quoted(images) + " --image " + quoted(image) + " --json");
  EXPECT_EQ(json["backend"], "embree");
  EXPECT_EQ(json["width"], 160);
  EXPECT_EQ(json["height"], 120);
  EXPECT_EQ(json["parts_visible"], 15);
  const int pixels = json["model_pixels"];
  EXPECT_GT(pixels, 1000);
  const cv::Mat labels = cv::imread((images / "labels.png").string(), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(labels.type(), CV_8UC3);
  EXPECT_EQ(labels.cols, 160);
  cv::Mat grey;
  cv::cvtColor(labels, grey, cv::COLOR_BGR2GRAY);
  EXPECT_EQ(cv::countNonZero(grey), pixels);
  const cv::Mat depth = cv::imread((images / "depth.png").string(), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(depth.type(), CV_16U);
  EXPECT_EQ(cv::countNonZero(depth), pixels);
  double lo = 0, hi = 0;
  cv::minMaxLoc(depth, &lo, &hi, nullptr, nullptr, depth > 0);
  EXPECT_GT(lo, 3000);  // the default camera stands 4 m from the body centre (millimetres)
  EXPECT_LT(hi, 5000);
  const cv::Mat overlay = cv::imread((images / "overlay.png").string());
  EXPECT_EQ(overlay.size(), labels.size());
  // Human text without --json.
  const auto text = run("render --bvh " + motion() + " --frame 0 --width 64 --height 48 --backend naive --force --out " +
                        quoted(images));
  ASSERT_EQ(text.rc, 0) << text.err;
  EXPECT_THAT(text.out, HasSubstr("naive"));
}

TEST_F(RenderCli, BadInputGivesOneLineErrorsAndNoOutput) {
  const fs::path images = dir_ / "bad";
  EXPECT_THAT(expect_failure("render --bvh " + motion() + " --frame 99999 --out " + quoted(images), images / "labels.png"),
              HasSubstr("frame 99999 is out of range"));
  EXPECT_THAT(expect_failure("render --bvh " + motion() + " --backend nope --out " + quoted(images)),
              HasSubstr("unknown renderer backend 'nope'"));
  expect_failure("render --bvh /no/such.bvh --out " + quoted(images));
  expect_failure("render --bvh " + motion() + " --width -5 --height 10 --out " + quoted(images));
}

}  // namespace
}  // namespace hypotrack
