// `hypotrack init`, and `track` and `batch` starting themselves, on real MP4s of a synthetic clip
// with a known pose (the MakeHuman body over a real photograph, no empty frame): MoveNet runs on
// every view, so these are slow tests.
#include <fmt/format.h>

#include <cmath>
#include <map>

#include <opencv2/videoio.hpp>

#include "cli/cli_fixture.hpp"
#include "hypotrack/io/bvh.hpp"
#include "hypotrack/model/body_model.hpp"

namespace hypotrack::cli_test {
namespace {
namespace fs = std::filesystem;

class InitCliTest : public CliTest {
protected:
  // Forward jumps from frame 300 at 30 frames/s (20 frames), 4 cameras, 320×240: made once per process.
  static fs::path synth() {
    static const fs::path dir = fs::temp_directory_path() / fmt::format("hypotrack_init_synth_{}", ::getpid());
    return dir;
  }
  void SetUp() override {
    if (!fs::exists(synth() / "calib.yaml")) {
      run_json(fmt::format("synth --bvh {} --frames 300:380:4 --cameras 4 --size 320x240 --empty-frames 0 --background {} "
                                 "--out {} --json",
                                 quoted(sample("cmu_01_01_forward_jumps.bvh")),
                                 quoted(fs::path(HYPOTRACK_DATA_DIR) / "frames" / "pose2sim_cam01_f030.jpg"), quoted(synth())));
    }
  }
  static void TearDownTestSuite() { fs::remove_all(synth()); }
  static std::string videos(int views) {
    std::string out;
    for (int v = 1; v <= views; ++v) out += " " + quoted(synth() / fmt::format("cam{}.mp4", v));
    return out;
  }
  static std::string cameras(int views) { return views == 4 ? "1,2,3,4" : "1,2"; }

  // The 15 true markers of video frame `frame` (synth's markers.jsonl).
  static nlohmann::json true_markers(int frame) {
    std::ifstream in(synth() / "markers.jsonl");
    for (std::string line; std::getline(in, line);)
      if (const auto j = nlohmann::json::parse(line); j.at("frame") == frame) return j.at("markers");
    ADD_FAILURE() << "no true markers of frame " << frame;
    return {};
  }
  static double mpjpe_mm(const nlohmann::json& a, const nlohmann::json& b) {
    double sum = 0.0;
    for (const auto& [name, p] : a.items()) {
      const auto& q = b.at(name);
      sum += std::hypot(p[0].get<double>() - q[0].get<double>(), p[1].get<double>() - q[1].get<double>(),
                        p[2].get<double>() - q[2].get<double>());
    }
    return 1000.0 * sum / static_cast<double>(a.size());
  }
  // stature_m of a marker set: ankle-knee-hip, the hips' midpoint to the neck, neck to head top.
  static double stature(const nlohmann::json& m) {
    const auto p = [&](const char* n) { return glm::dvec3(m.at(n)[0], m.at(n)[1], m.at(n)[2]); };
    const double legs = 0.5 * (glm::length(p("left_ankle") - p("left_knee")) + glm::length(p("left_knee") - p("left_hip")) +
                               glm::length(p("right_ankle") - p("right_knee")) + glm::length(p("right_knee") - p("right_hip")));
    return legs + glm::length(0.5 * (p("left_hip") + p("right_hip")) - p("neck")) + glm::length(p("neck") - p("head_top"));
  }
};

TEST_F(InitCliTest, FindsTheSkeletonAndFirstPoseThatTrackThenStartsFrom) {
  const auto out = dir_ / "init";
  const auto report = run_json("init --video" + videos(4) + " --calib " + quoted(synth() / "calib.yaml") + " --frame 4 --out " +
                               quoted(out) + " --json");
  for (const char* file : {"skeleton.bvh", "pose.json", "body.yaml", "init.json", "overlay_cam1.png", "overlay_cam4.png"})
    EXPECT_TRUE(fs::exists(out / file)) << file;
  EXPECT_EQ(report.at("frame"), 4);
  EXPECT_EQ(report.at("skeleton"), "template");
  const auto truth = true_markers(4);
  const double error = mpjpe_mm(report.at("markers"), truth);
  std::cout << "init: MPJPE " << error << " mm, height " << report.at("height_m") << " m against " << stature(truth) << "\n";
  EXPECT_LT(error, 80.0);
  EXPECT_NEAR(report.at("height_m").get<double>(), stature(truth), 0.06);
  // What it wrote is what track takes: the skeleton, the pose and the fitted body.
  const auto body = run_json("body " + quoted(out / "skeleton.bvh") + " --mapping " + quoted(out / "body.yaml") + " --json");
  EXPECT_EQ(body.at("family"), "3dsmax");
  const auto tracked = run_json("track --video" + videos(4) + " --calib " + quoted(synth() / "calib.yaml") + " --init " +
                                quoted(out / "pose.json") + " --skeleton " + quoted(out / "skeleton.bvh") + " --body " +
                                quoted(out / "body.yaml") + " --frames 4:6 --no-overlays --out " +
                                quoted(dir_ / "track") + " --json");
  EXPECT_EQ(tracked.at("first_pose").at("found_by"), "given");
  EXPECT_EQ(tracked.at("frames"), 2);
}

TEST_F(InitCliTest, TrackWithoutAFirstPoseStartsItselfAndKeepsAGivenSkeleton) {
  const auto out = dir_ / "track";
  const auto summary = run_json("track --video" + videos(2) + " --calib " + quoted(synth() / "calib.yaml") + " --cameras " +
                                cameras(2) + " --frames 0:3 --no-overlays --out " + quoted(out) + " --json");
  EXPECT_EQ(summary.at("first_pose").at("found_by"), "init");
  EXPECT_EQ(summary.at("frames"), 3);
  EXPECT_TRUE(fs::exists(out / "skeleton.bvh"));
  EXPECT_TRUE(fs::exists(out / "init.json"));
  // The first frame is the pose init found, the later ones searched.
  std::ifstream in(out / "frames.jsonl");
  double sum = 0.0;
  for (std::string line; std::getline(in, line);) {
    const auto j = nlohmann::json::parse(line);
    EXPECT_EQ(j.at("termination") == "initial pose", j.at("frame") == 0);
    sum += mpjpe_mm(j.at("markers"), true_markers(j.at("frame").get<int>()));
  }
  std::cout << "track started by init, 2 views: MPJPE " << sum / 3 << " mm\n";
  EXPECT_LT(sum / 3, 120.0);

  // With --skeleton, the lengths stay the given skeleton's.
  const auto truth = synth() / "truth.bvh";
  const auto kept = run_json("track --video" + videos(2) + " --calib " + quoted(synth() / "calib.yaml") + " --cameras " + cameras(2) +
                             " --skeleton " + quoted(truth) + " --frames 0:1 --no-overlays --out " + quoted(dir_ / "kept") + " --json");
  EXPECT_EQ(kept.at("first_pose").at("skeleton"), "given");
  const BvhFile given = read_bvh(truth), found = read_bvh(dir_ / "kept" / "skeleton.bvh");
  ASSERT_EQ(found.skeleton.joints.size(), given.skeleton.joints.size());
  for (std::size_t j = 0; j < given.skeleton.joints.size(); ++j)
    EXPECT_NEAR(glm::length(found.skeleton.joints[j].offset - given.skeleton.joints[j].offset), 0.0, 1e-5) << j;
}

// With keypoints none: the visual hull of the foregrounds and the pose library, as init.json
// says; track starts itself the same way. The clip opens with 3 empty frames for the background
// (the fixture's has none, and its temporal median holds the person, who stands before jumping).
TEST_F(InitCliTest, WithoutKeypointsFindsTheFirstPoseFromTheVisualHull) {
  const auto clip = dir_ / "clip";
  run_json(fmt::format("synth --bvh {} --frames 300:340:4 --cameras 4 --size 320x240 --empty-frames 3 --background {} --out {} --json",
                       quoted(sample("cmu_01_01_forward_jumps.bvh")),
                       quoted(fs::path(HYPOTRACK_DATA_DIR) / "frames" / "pose2sim_cam01_f030.jpg"), quoted(clip)));
  std::string all;
  for (int v = 1; v <= 4; ++v) all += " " + quoted(clip / fmt::format("cam{}.mp4", v));
  const std::string given = " --calib " + quoted(clip / "calib.yaml") + " --keypoints none --empty-frames 3 --backend embree";
  const auto out = dir_ / "hull";
  const auto report = run_json("init --video" + all + given + " --frame 3 --out " + quoted(out) + " --json");
  for (const char* file : {"skeleton.bvh", "pose.json", "body.yaml", "init.json", "overlay_cam1.png", "overlay_cam4.png"})
    EXPECT_TRUE(fs::exists(out / file)) << file;
  const auto written = nlohmann::json::parse(slurp(out / "init.json"));
  EXPECT_EQ(written.at("method"), "visual hull");
  EXPECT_EQ(written.at("keypoints"), "none");
  EXPECT_GT(written.at("hull").at("voxels").get<int>(), 0);
  EXPECT_GT(written.at("pose_library").at("poses").get<int>(), 0);
  EXPECT_EQ(written.at("yaw_seeds"), 16);
  EXPECT_EQ(written.at("candidates").size(), 3u);
  // Frame 3 of the clip is the motion's frame 300 (the fixture's frame 0).
  std::ifstream in(clip / "markers.jsonl");
  nlohmann::json truth;
  for (std::string line; std::getline(in, line);)
    if (const auto j = nlohmann::json::parse(line); j.at("frame") == 3) truth = j.at("markers");
  const double error = mpjpe_mm(report.at("markers"), truth);
  std::cout << "init without keypoints: MPJPE " << error << " mm, height " << report.at("height_m") << " m against "
            << stature(truth) << ", " << report.at("ms").at("total") << " ms\n";
  // Measured 82 mm and 12 cm short: the jumper crouches before the jump, which the hull cannot
  // tell from a shorter person standing taller.
  EXPECT_LT(error, 150.0);
  EXPECT_NEAR(report.at("height_m").get<double>(), stature(truth), 0.2);

  std::string two;
  for (int v = 1; v <= 2; ++v) two += " " + quoted(clip / fmt::format("cam{}.mp4", v));
  const auto summary = run_json("track --video" + two + given + " --cameras 1,2 --frames 3:5 --no-overlays --out " +
                                quoted(dir_ / "track") + " --json");
  EXPECT_EQ(summary.at("first_pose").at("found_by"), "init");
  EXPECT_EQ(summary.at("first_pose").at("method"), "visual hull");
  EXPECT_EQ(summary.at("frames"), 2);

  // With --skeleton the hull finds only the pose: the lengths stay the given skeleton's.
  const auto kept = dir_ / "kept";
  run_json("init --video" + all + given + " --frame 3 --skeleton " + quoted(clip / "truth.bvh") + " --out " + quoted(kept) + " --json");
  EXPECT_EQ(nlohmann::json::parse(slurp(kept / "init.json")).at("method"), "visual hull");
  const BvhFile skeleton = read_bvh(clip / "truth.bvh"), found = read_bvh(kept / "skeleton.bvh");
  ASSERT_EQ(found.skeleton.joints.size(), skeleton.skeleton.joints.size());
  for (std::size_t j = 0; j < skeleton.skeleton.joints.size(); ++j)
    EXPECT_NEAR(glm::length(found.skeleton.joints[j].offset - skeleton.skeleton.joints[j].offset), 0.0, 1e-5) << j;
}

// A manifest sequence with only videos and calib: init runs on its first frame, and a run killed
// after a checkpoint resumes to the same outputs as one never stopped.
TEST_F(InitCliTest, BatchSequenceWithOnlyVideosAndCalibResumesToIdenticalOutputs) {
  const std::string manifest =
      fmt::format("defaults: {{cameras: [1, 2], overlays: false, backend: embree}}\nsequences:\n"
                  "  - {{name: jumps, videos: [{}, {}], calib: {}, frames: \"0:5\"}}\n",
                  (synth() / "cam1.mp4").string(), (synth() / "cam2.mp4").string(), (synth() / "calib.yaml").string());
  const auto file = write("batch.yaml", manifest);
  const auto args = [&](const char* out) {
    return "batch " + quoted(file) + " --out " + quoted(dir_ / out) + " --checkpoint-every 2 --checkpoint-seconds 0 --json";
  };
  const auto ref = run_json(args("ref"));
  ASSERT_EQ(ref.at("sequences").size(), 1u);
  EXPECT_EQ(ref["sequences"][0]["frames"], 5) << ref.dump();
  EXPECT_TRUE(fs::exists(dir_ / "ref" / "jumps" / "skeleton.bvh"));
  const auto killed = run(args("resumed") + " --fault frame:3");
  EXPECT_NE(killed.rc, 0);
  const auto resumed = run_json(args("resumed"));
  EXPECT_EQ(resumed["sequences"][0]["resumed_from"], 2) << resumed.dump();
  EXPECT_EQ(resumed["sequences"][0]["outputs_digest"], ref["sequences"][0]["outputs_digest"]);
  for (const char* f : {"motion.bvh", "frames.jsonl", "skeleton.bvh", "init.json", "summary.json"})
    EXPECT_TRUE(slurp(dir_ / "resumed" / "jumps" / f) == slurp(dir_ / "ref" / "jumps" / f)) << f;
}

// The person leaves every view for three frames and comes back a metre further on: those frames
// are lost (the last pose held), and the track re-initialises where the person is again.
TEST_F(InitCliTest, APersonWhoLeavesAndComesBackIsTakenUpAgain) {
  // The walk's frames 0-4, three empty frames (the same cameras' scene), then its frames 24-29,
  // over a plain background (the photographs hold other people, whom init would take up).
  const auto walk = [&](const fs::path& out, int empty) {
    run_json(fmt::format("synth --bvh {} --frames 600:720:4 --cameras 4 --size 320x240 --empty-frames {} --background '#6a7f5e' "
                         "--out {} --json",
                         quoted(sample("cmu_131_01_start_walk_stop.bvh")), empty, quoted(out)));
  };
  walk(dir_ / "person", 0);
  walk(dir_ / "empty", 3);
  const std::vector<std::pair<std::string, int>> order = {{"person", 0}, {"person", 1}, {"person", 2},  {"person", 3},
                                                          {"person", 4}, {"empty", 0},  {"empty", 1},   {"empty", 2},
                                                          {"person", 24}, {"person", 25}, {"person", 26}, {"person", 27},
                                                          {"person", 28}, {"person", 29}};
  fs::create_directories(dir_ / "clip");
  std::string videos;
  for (int v = 1; v <= 4; ++v) {
    videos += " " + quoted(dir_ / "clip" / fmt::format("cam{}.mp4", v));
    std::map<std::string, std::vector<cv::Mat>> frames;
    for (const char* source : {"person", "empty"}) {
      cv::VideoCapture in((dir_ / source / fmt::format("cam{}.mp4", v)).string());
      for (cv::Mat f; in.read(f);) frames[source].push_back(f.clone());
    }
    cv::VideoWriter out((dir_ / "clip" / fmt::format("cam{}.mp4", v)).string(), cv::VideoWriter::fourcc('m', 'p', '4', 'v'), 30.0,
                        cv::Size(320, 240));
    for (const auto& [source, k] : order) out.write(frames.at(source).at(static_cast<std::size_t>(k)));
  }
  fs::copy_file(dir_ / "person" / "calib.yaml", dir_ / "clip" / "calib.yaml");
  const auto out = dir_ / "track";
  const auto summary = run_json("track --video" + videos + " --calib " + quoted(dir_ / "clip" / "calib.yaml") + " --no-overlays --out " + quoted(out) + " --json");
  std::cout << "lost " << summary.at("lost_frames").dump() << ", re-initialised " << summary.at("reinit_frames").dump() << "\n";
  EXPECT_EQ(summary.at("frames"), 14);
  // The true markers of the clip's frames where the person is.
  std::map<int, nlohmann::json> truth;
  std::ifstream markers(dir_ / "person" / "markers.jsonl");
  for (std::string line; std::getline(markers, line);) {
    const auto j = nlohmann::json::parse(line);
    for (std::size_t k = 0; k < order.size(); ++k)
      if (order[k].first == "person" && order[k].second == j.at("frame")) truth[static_cast<int>(k)] = j.at("markers");
  }
  EXPECT_EQ(summary.at("lost_frames"), nlohmann::json({5, 6, 7}));
  EXPECT_EQ(summary.at("reinit_frames"), nlohmann::json({8})) << "taken up again where the person came back";
  // As well tracked after as before (the clip is small: 320×240, the person about 80 pixels tall).
  double before = 0.0, after = 0.0;
  std::ifstream in(out / "frames.jsonl");
  for (std::string line; std::getline(in, line);) {
    const auto j = nlohmann::json::parse(line);
    const int frame = j.at("frame");
    if (frame >= 5 && frame <= 7) continue;
    const double error = mpjpe_mm(j.at("markers"), truth.at(frame));
    std::cout << "frame " << frame << (j.value("reinit", false) ? " (re-initialised)" : "") << ": " << error << " mm\n";
    (frame < 5 ? before : after) += error / (frame < 5 ? 5.0 : 6.0);
  }
  EXPECT_LT(after, 1.5 * before);
  EXPECT_EQ(summary.at("reinits").get<std::size_t>(), summary.at("reinit_frames").size());
}

}  // namespace
}  // namespace hypotrack::cli_test
