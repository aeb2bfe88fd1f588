// The Tracker loop on a small synthetic two-view walk: accuracy against the true motion,
// determinism, Embree against Vulkan, and state save/restore mid-sequence.
#include "hypotrack/track/tracker.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <numeric>

#include "hypotrack/track/track_output.hpp"
#include "hypotrack/util/error.hpp"
#include "synthetic_sequence.hpp"

namespace hypotrack::track_test {
namespace {

std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// frames.jsonl without the timings (the only thing that may differ between two runs).
std::string without_timings(const std::filesystem::path& jsonl) {
  std::string out;
  for (auto line : read_jsonl(jsonl)) {
    line.erase("ms");
    out += line.dump() + "\n";
  }
  return out;
}

class TrackerTest : public ::testing::Test {
protected:
  static void SetUpTestSuite() {
    root_ = new std::filesystem::path(std::filesystem::temp_directory_path() /
                                      ("hypotrack_tracker_test_" + std::to_string(::getpid())));
    seq_ = new SyntheticSequence(make_synthetic_sequence(*root_ / "seq"));
  }
  static void TearDownTestSuite() {
    std::filesystem::remove_all(*root_);
    delete seq_;
    delete root_;
  }

  static TrackJob job(const std::string& out, const std::string& backend = "embree") {
    TrackJob j;
    j.videos = seq_->videos;
    j.calib = seq_->calib;
    j.init = initial_pose_from_bvh(seq_->truth.string() + ":0");
    j.frames = {seq_->empty_frames, seq_->empty_frames + seq_->frames, 1};
    j.out = *root_ / out;
    j.options.backend = backend;
    j.options.validation = true;
    j.options.scale = 1.0;
    j.progress = false;
    return j;
  }

  static std::filesystem::path* root_;
  static SyntheticSequence* seq_;
};
std::filesystem::path* TrackerTest::root_ = nullptr;
SyntheticSequence* TrackerTest::seq_ = nullptr;

TEST_F(TrackerTest, RecoversTheWalkAndIsDeterministic) {
  const TrackJob a = job("a");
  const nlohmann::json summary = run_track(a);
  EXPECT_EQ(summary["frames"], seq_->frames);
  for (const char* f : {"motion.bvh", "frames.jsonl", "summary.json", "overlay_cam1.mp4", "overlay_cam2.mp4"})
    EXPECT_TRUE(std::filesystem::exists(a.out / f)) << f;
  const std::vector<double> e = errors_mm(a.out / "frames.jsonl", seq_->truth);
  ASSERT_EQ(static_cast<int>(e.size()), seq_->frames);
  EXPECT_LT(e[0], 1e-3);   // the given first pose (to and from the 22 DOFs)
  const double mean = std::accumulate(e.begin(), e.end(), 0.0) / static_cast<double>(e.size());
  RecordProperty("mpjpe_mm", std::to_string(mean));
  for (std::size_t k = 0; k < e.size(); ++k) std::cerr << "frame " << k << ": " << e[k] << " mm\n";
  EXPECT_LT(mean, 40.0);
  EXPECT_LT(*std::max_element(e.begin(), e.end()), 60.0);
  // The BVH holds the input skeleton with one frame per tracked frame.
  const BvhFile motion = read_bvh(a.out / "motion.bvh");
  EXPECT_EQ(motion.motion.frame_count, seq_->frames);
  EXPECT_EQ(motion.skeleton.channel_count, read_bvh(seq_->truth).skeleton.channel_count);

  const TrackJob b = job("b");
  run_track(b);
  EXPECT_EQ(slurp(a.out / "motion.bvh"), slurp(b.out / "motion.bvh"));
  EXPECT_EQ(without_timings(a.out / "frames.jsonl"), without_timings(b.out / "frames.jsonl"));
}

TEST_F(TrackerTest, EmbreeAndVulkanAgreeWithinOneMillimetre) {
  TrackJob e = job("embree"), v = job("vulkan", "vulkan");
  e.overlays = v.overlays = false;
  e.frames.stop = v.frames.stop = seq_->empty_frames + 3;
  try {
    run_track(v);
  } catch (const Error& err) {
    GTEST_SKIP() << "no Vulkan device: " << err.what();
  }
  run_track(e);
  const auto le = read_jsonl(e.out / "frames.jsonl"), lv = read_jsonl(v.out / "frames.jsonl");
  ASSERT_EQ(le.size(), lv.size());
  for (std::size_t k = 0; k < le.size(); ++k) EXPECT_LT(mpjpe_mm(markers_of(le[k]), markers_of(lv[k])), 1.0) << k;
}

TEST_F(TrackerTest, StateRestoredMidSequenceContinuesExactly) {
  const TrackJob j = job("unused");
  std::vector<Camera> cameras = cameras_for_videos(j.calib, j.videos);
  std::vector<std::vector<cv::Mat>> background(cameras.size());
  for (std::size_t v = 0; v < cameras.size(); ++v)
    for (int k = 0; k < seq_->empty_frames; ++k) background[v].push_back(read_video_frame(j.videos[v], k));
  const auto frames_at = [&](int index) {
    std::vector<cv::Mat> f;
    for (const auto& video : j.videos) f.push_back(read_video_frame(video, index));
    return f;
  };
  const int first = seq_->empty_frames;
  Tracker whole(j.init, cameras, j.options);
  whole.initialise_background(background);
  whole.track(frames_at(first), first);
  whole.track(frames_at(first + 1), first + 1);
  const nlohmann::json saved = whole.state();
  const FrameRecord expected = whole.track(frames_at(first + 2), first + 2);

  Tracker resumed(j.init, cameras, j.options);
  resumed.restore(nlohmann::json::parse(saved.dump()));   // through text, as a checkpoint file holds it
  EXPECT_EQ(resumed.state().dump(), saved.dump());
  const FrameRecord got = resumed.track(frames_at(first + 2), first + 2);
  EXPECT_EQ(got.channels, expected.channels);
  EXPECT_EQ(got.terms.total, expected.terms.total);
  EXPECT_EQ(resumed.state().dump(), whole.state().dump());

  EXPECT_THROW(resumed.restore(nlohmann::json{{"started", true}}), Error);
}

}  // namespace
}  // namespace hypotrack::track_test
