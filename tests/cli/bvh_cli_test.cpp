// `hypotrack bvh ...` run as a user would: the real binary, JSON on stdout, one-line errors.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <unistd.h>

#include "cli/cli_fixture.hpp"
#include "hypotrack/io/bvh.hpp"

namespace hypotrack {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

class BvhCli : public cli_test::CliTest {};

TEST_F(BvhCli, InfoOnEveryCommittedFile) {
  struct Expected {
    const char* file;
    int joints, channels, frames;
    double frame_time;
    const char* root;
    double units_scale;
  };
  for (const auto& e : {Expected{"cmu_131_01_start_walk_stop.bvh", 31, 96, 994, 0.0083333, "Hips", 0.056444},
                        Expected{"cmu_01_01_forward_jumps.bvh", 31, 96, 2752, 0.0083333, "Hips", 0.056444},
                        Expected{"cmu_60_12_salsa_lead_scaled.bvh", 43, 132, 1690, 0.008333, "hip", 1.0},
                        Expected{"cmu_02_01_walk_iclone.bvh", 101, 306, 171, 0.016667, "RL_BoneRoot", 0.01}}) {
    SCOPED_TRACE(e.file);
    const auto j = run_json("bvh info " + quoted(sample(e.file)) + " --json");
    EXPECT_EQ(j["joints"], e.joints);
    EXPECT_EQ(j["channels"], e.channels);
    EXPECT_EQ(j["frames"], e.frames);
    EXPECT_DOUBLE_EQ(j["frame_time"].get<double>(), e.frame_time);
    EXPECT_EQ(j["root"], e.root);
    EXPECT_DOUBLE_EQ(j["units_scale"].get<double>(), e.units_scale);
    EXPECT_EQ(j["up_axis"], "y");
    EXPECT_DOUBLE_EQ(j["duration_s"].get<double>(), e.frames * e.frame_time);
  }
  // Text output names the file and the figures.
  const auto text = run("bvh info " + quoted(sample("cmu_131_01_start_walk_stop.bvh")));
  EXPECT_EQ(text.rc, 0);
  EXPECT_THAT(text.out, HasSubstr("joints 31 (root Hips)"));
}

TEST_F(BvhCli, JointsMatchForwardKinematics) {
  const auto file = sample("cmu_131_01_start_walk_stop.bvh");
  const auto bvh = read_bvh(file);
  std::vector<glm::dmat4> metric(bvh.skeleton.joints.size()), raw(metric.size());
  forward_kinematics_metric(bvh.skeleton, bvh.motion.frame(500), metric);
  forward_kinematics(bvh.skeleton, bvh.motion.frame(500), raw);

  const auto m = run_json("bvh joints " + quoted(file) + " --frame 500 --json");
  const auto r = run_json("bvh joints " + quoted(file) + " --frame 500 --raw --json");
  EXPECT_EQ(m["frame"], 500);
  EXPECT_EQ(m["units"], "m");
  EXPECT_EQ(r["units"], "file");
  ASSERT_EQ(m["joints"].size(), 31u);
  ASSERT_EQ(r["joints"].size(), 31u);
  for (std::size_t j = 0; j < metric.size(); ++j) {
    EXPECT_EQ(m["joints"][j]["name"], bvh.skeleton.joints[j].name);
    for (int a = 0; a < 3; ++a) {
      EXPECT_DOUBLE_EQ(m["joints"][j]["position"][a].get<double>(), metric[j][3][a]);
      EXPECT_DOUBLE_EQ(r["joints"][j]["position"][a].get<double>(), raw[j][3][a]);
    }
  }
  // Metres, Y up: the hips about a metre above the lowest joint.
  double lowest = 1e9;
  for (const auto& joint : m["joints"]) lowest = std::min(lowest, joint["position"][1].get<double>());
  const double hips = m["joints"][0]["position"][1].get<double>() - lowest;
  EXPECT_GT(hips, 0.8);
  EXPECT_LT(hips, 1.0);
}

TEST_F(BvhCli, ConvertRangeStepUnitsAndUpAxis) {
  const auto file = sample("cmu_02_01_walk_iclone.bvh");
  const auto out = dir_ / "out.bvh";
  const auto c = run_json("bvh convert " + quoted(file) + " " + quoted(out) +
                          " --start 10 --end 100 --step 3 --to-metres --up z --json");
  EXPECT_EQ(c["frames"], 31);  // 10, 13, ..., 100
  const auto info = run_json("bvh info " + quoted(out) + " --json");
  EXPECT_EQ(info["frames"], 31);
  EXPECT_DOUBLE_EQ(info["frame_time"].get<double>(), 3 * 0.016667);
  EXPECT_DOUBLE_EQ(info["units_scale"].get<double>(), 1.0);
  EXPECT_EQ(info["up_axis"], "z");
  EXPECT_EQ(info["joints"], 101);

  // The converted file's frame 1 is the original frame 13: the same metric pose (to the 6 decimals
  // written), and in its own axes Z is up.
  const auto before = run_json("bvh joints " + quoted(file) + " --frame 13 --json");
  const auto after = run_json("bvh joints " + quoted(out) + " --frame 1 --json");
  const auto raw = run_json("bvh joints " + quoted(out) + " --frame 1 --raw --json");
  ASSERT_EQ(after["joints"].size(), before["joints"].size());
  for (std::size_t j = 0; j < before["joints"].size(); ++j)
    for (int a = 0; a < 3; ++a)
      EXPECT_NEAR(after["joints"][j]["position"][a].get<double>(), before["joints"][j]["position"][a].get<double>(), 2e-5);
  EXPECT_NEAR(raw["joints"][1]["position"][2].get<double>(), before["joints"][1]["position"][1].get<double>(), 2e-5);

  // --scale: lengths in the file grow, the metric pose does not.
  const auto scaled = dir_ / "scaled.bvh";
  run_json("bvh convert " + quoted(file) + " " + quoted(scaled) + " --scale 10 --json");
  const auto a = run_json("bvh joints " + quoted(file) + " --frame 5 --raw --json");
  const auto b = run_json("bvh joints " + quoted(scaled) + " --frame 5 --raw --json");
  EXPECT_NEAR(b["joints"][1]["position"][1].get<double>(), 10 * a["joints"][1]["position"][1].get<double>(), 1e-4);
}

// Bad input: one line naming the file (and line), a non-zero exit, no output file.
TEST_F(BvhCli, BadInputFailsWithOneLineAndNoOutput) {
  const auto bad = write("bad.bvh",
                         "HIERARCHY\nROOT a\n{\n OFFSET 0 0 0\n CHANNELS 3 Xrotation Yrotation Zrotation\n"
                         " End Site\n {\n  OFFSET 0 1 0\n }\n}\nMOTION\nFrames: 2\nFrame Time: 0.01\n1 2 3\n4 5\n");
  const auto out = dir_ / "out.bvh";
  for (const std::string& args : {"bvh info " + quoted(bad), "bvh joints " + quoted(bad) + " --frame 0 --json",
                                  "bvh convert " + quoted(bad) + " " + quoted(out)}) {
    SCOPED_TRACE(args);
    const auto r = run(args);
    EXPECT_NE(r.rc, 0);
    EXPECT_TRUE(r.out.empty());
    EXPECT_EQ(r.err, "hypotrack: error: " + bad.string() + ":15: wrong number of values: 2 instead of 3 (truncated?)\n");
    EXPECT_FALSE(fs::exists(out));
  }
  // Bad options on a good file: still one line and no file.
  const auto good = sample("cmu_131_01_start_walk_stop.bvh");
  for (const char* opts : {"--step 0", "--start 900 --end 2000", "--start 5 --end 4", "--up w", "--scale -2",
                                  "--scale 2 --to-metres", "--precision 30"}) {
    SCOPED_TRACE(opts);
    const auto r = run("bvh convert " + quoted(good) + " " + quoted(out) + " " + std::string(opts));
    EXPECT_NE(r.rc, 0);
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_FALSE(fs::exists(out));
  }
  const auto r = run("bvh joints " + quoted(good) + " --frame 994");
  EXPECT_NE(r.rc, 0);
  EXPECT_THAT(r.err, HasSubstr("--frame 994 is outside frames 0..993"));
  const auto missing = run("bvh info " + quoted(dir_ / "none.bvh"));
  EXPECT_NE(missing.rc, 0);
  EXPECT_THAT(missing.err, HasSubstr("none.bvh: no such file"));
  // Nothing but stderr.txt and bad.bvh is left in the folder.
  EXPECT_EQ(std::distance(fs::directory_iterator(dir_), fs::directory_iterator()), 2);
}

}  // namespace
}  // namespace hypotrack
