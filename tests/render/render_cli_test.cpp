// `hypotrack render` run as a user would: the real binary, images on disk, JSON on stdout.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <unistd.h>

namespace hypotrack {
namespace {

namespace fs = std::filesystem;
using testing::HasSubstr;

class RenderCli : public testing::Test {
protected:
  RenderCli() : dir_(fs::temp_directory_path() / ("hypotrack_render_cli_" + std::to_string(::getpid()))) {
    fs::create_directories(dir_);
  }
  ~RenderCli() override { fs::remove_all(dir_); }

  int run(const std::string& args, std::string& out, std::string& err) const {
    const auto err_file = dir_ / "stderr.txt";
    const std::string command = std::string("'") + HYPOTRACK_CLI + "' " + args + " 2>'" + err_file.string() + "'";
    FILE* pipe = ::popen(command.c_str(), "r");
    if (pipe == nullptr) return -1;
    std::array<char, 4096> buffer{};
    out.clear();
    while (std::fgets(buffer.data(), buffer.size(), pipe) != nullptr) out += buffer.data();
    const int status = ::pclose(pipe);
    std::ifstream in(err_file);
    err.clear();
    for (std::string line; std::getline(in, line);) err += line + '\n';
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }
  static std::string motion() { return std::string(HYPOTRACK_DATA_DIR) + "/mocap/cmu_131_01_start_walk_stop.bvh"; }
  fs::path dir_;
};

TEST_F(RenderCli, WritesLabelDepthAndOverlayImages) {
  std::string out, err;
  const fs::path images = dir_ / "out";
  const std::string image = std::string(HYPOTRACK_DATA_DIR) + "/frames/pose2sim_cam01_f030.jpg";
  ASSERT_EQ(run("render --bvh '" + motion() + "' --frame 650 --width 160 --height 120 --out '" + images.string() +
                    "' --image '" + image + "' --json",
                out, err),
            0)
      << err;
  const auto json = nlohmann::json::parse(out);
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
  ASSERT_EQ(run("render --bvh '" + motion() + "' --frame 0 --width 64 --height 48 --backend naive --out '" +
                    images.string() + "'",
                out, err),
            0);
  EXPECT_THAT(out, HasSubstr("naive"));
}

TEST_F(RenderCli, BadInputGivesOneLineErrorsAndNoOutput) {
  std::string out, err;
  const fs::path images = dir_ / "bad";
  EXPECT_NE(run("render --bvh '" + motion() + "' --frame 99999 --out '" + images.string() + "'", out, err), 0);
  EXPECT_THAT(err, HasSubstr("frame 99999 is out of range"));
  EXPECT_FALSE(fs::exists(images / "labels.png"));
  EXPECT_NE(run("render --bvh '" + motion() + "' --backend nope --out '" + images.string() + "'", out, err), 0);
  EXPECT_THAT(err, HasSubstr("unknown renderer backend 'nope'"));
  EXPECT_NE(run("render --bvh /no/such.bvh --out '" + images.string() + "'", out, err), 0);
  EXPECT_NE(run("render --bvh '" + motion() + "' --width -5 --height 10 --out '" + images.string() + "'", out, err), 0);
}

}  // namespace
}  // namespace hypotrack
