// `hypotrack eval` run as a user would, on a synth folder: zero against the truth itself, the
// JSON contract, the plot, and one-line errors for mismatches.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "cli/cli_fixture.hpp"

namespace hypotrack {
namespace {

namespace fs = std::filesystem;

class EvalCli : public cli_test::CliTest {
protected:
  fs::path synth() const {
    const fs::path out = dir_ / "truth";
    run_json("synth --bvh " + quoted(sample("cmu_01_01_forward_jumps.bvh")) + " --frames 0:40:4 --cameras 1 --size 32x24 --out " +
             quoted(out) + " --json");
    return out;
  }
};

TEST_F(EvalCli, TruthAgainstItselfIsZero) {
  const fs::path truth = synth();
  const fs::path plot = dir_ / "plot.png";
  const auto json = run_json("eval --truth " + quoted(truth) + " --estimate " + quoted(truth / "markers.jsonl") + " --plot " +
                             quoted(plot) + " --json");
  EXPECT_EQ(json["frames"], 10);
  EXPECT_EQ(json["mpjpe_mm"], 0.0);
  EXPECT_LT(json["pa_mpjpe_mm"].get<double>(), 1e-6);
  EXPECT_EQ(json["root_aligned_mpjpe_mm"], 0.0);
  EXPECT_FALSE(json.contains("camera"));
  EXPECT_EQ(json["pck_50mm"], 1.0);
  EXPECT_EQ(json["per_joint_mm"].size(), 15u);
  EXPECT_EQ(json["per_frame_mm"].size(), 10u);
  EXPECT_FALSE(cv::imread(plot.string()).empty());

  // A tracked BVH against the truth BVH of the same skeleton.
  const auto bvh = run_json("eval --truth " + quoted(truth) + " --estimate " + quoted(truth / "truth.bvh") + " --plot " +
                            quoted(plot) + " --json");
  EXPECT_EQ(bvh["mpjpe_mm"], 0.0);

  // --camera: the pelvis error along and across that camera's line of sight (the folder's calib.yaml).
  const auto ray = run_json("eval --truth " + quoted(truth) + " --estimate " + quoted(truth / "markers.jsonl") + " --plot " +
                            quoted(plot) + " --camera 1 --json");
  EXPECT_EQ(ray["camera"]["name"], "cam1");
  EXPECT_EQ(ray["camera"]["pelvis_along_ray_mm"], 0.0);
  EXPECT_EQ(ray["camera"]["per_frame_along_ray_mm"].size(), 10u);
  EXPECT_NE(expect_failure("eval --truth " + quoted(truth) + " --estimate " + quoted(truth / "markers.jsonl") + " --camera 2")
                .find("no camera '2'"),
            std::string::npos);
  EXPECT_NE(expect_failure("eval --truth " + quoted(truth / "markers.jsonl") + " --estimate " + quoted(truth / "markers.jsonl") +
                           " --camera 1")
                .find("--camera needs --calib"),
            std::string::npos);
}

TEST_F(EvalCli, MismatchesAreOneLineErrors) {
  const fs::path truth = synth();
  // A track folder missing the last frame.
  fs::create_directories(dir_ / "track");
  {
    std::ifstream in(truth / "markers.jsonl");
    std::ofstream out(dir_ / "track" / "frames.jsonl");
    std::string line;
    for (int k = 0; k < 9 && std::getline(in, line); ++k) out << line << '\n';
  }
  EXPECT_NE(expect_failure("eval --truth " + quoted(truth) + " --estimate " + quoted(dir_ / "track")).find("missing frame 9"),
            std::string::npos);
  EXPECT_NE(expect_failure("eval --truth " + quoted(truth) + " --estimate " + quoted(sample("cmu_131_01_start_walk_stop.bvh")))
                .find("skeleton mismatch"),
            std::string::npos);
}

}  // namespace
}  // namespace hypotrack
