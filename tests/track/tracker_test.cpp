// The Tracker loop on a small synthetic two-view walk: accuracy against the true motion,
// determinism, Embree against Vulkan, and state save/restore mid-sequence.
#include "hypotrack/track/tracker.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <cmath>
#include <numeric>

#include "hypotrack/keypoints/model_keypoints.hpp"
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
    TrackJob j = sequence_job(*seq_, *root_ / out, backend);
    j.options.validation = true;
    j.options.scale = 1.0;
    j.overlays = true;
    return j;
  }

  // Every view's leading empty frames, and every view's frame `index`.
  static std::vector<std::vector<cv::Mat>> empty_backgrounds(const TrackJob& j) {
    std::vector<std::vector<cv::Mat>> background(j.videos.size());
    for (std::size_t v = 0; v < j.videos.size(); ++v)
      for (int k = 0; k < seq_->empty_frames; ++k) background[v].push_back(read_video_frame(j.videos[v], k));
    return background;
  }
  static std::vector<cv::Mat> frames_of(const TrackJob& j, int index) {
    std::vector<cv::Mat> f;
    for (const auto& video : j.videos) f.push_back(read_video_frame(video, index));
    return f;
  }

  static std::filesystem::path* root_;
  static SyntheticSequence* seq_;
};
std::filesystem::path* TrackerTest::root_ = nullptr;
SyntheticSequence* TrackerTest::seq_ = nullptr;

// A true pose whose angle is written on the other side of ±180° is the same pose: the CC_Base
// right thigh's Z rotation has limits [-240, -120], and a motion that writes -180.31° as 179.69°
// (a held-out CMU run did, in its first frame) must start the track, not be refused.
TEST(TrackerInit, AcceptsATrueFirstFrameWrittenPast180) {
  const std::filesystem::path data = HYPOTRACK_DATA_DIR;
  BvhFile bvh = read_bvh(data / "mocap" / "cmu_02_01_walk_iclone.bvh");
  const int joint = bvh.skeleton.find("CC_Base_R_Thigh");
  ASSERT_GE(joint, 0);
  const Joint& thigh = bvh.skeleton.joints[static_cast<std::size_t>(joint)];
  const auto z = std::find(thigh.channels.begin(), thigh.channels.end(), Channel::Zrotation);
  ASSERT_NE(z, thigh.channels.end());
  double& angle = bvh.motion.frame(0)[static_cast<std::size_t>(thigh.first_channel + (z - thigh.channels.begin()))];
  ASSERT_LT(angle, -120.0);
  angle += 360.0;   // -170.43 written as 189.57, past the upper limit unless wrapped
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / ("hypotrack_wrap_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  write_bvh(dir / "truth.bvh", bvh);
  TrackerOptions options;
  options.backend = "embree";
  EXPECT_NO_THROW(Tracker(initial_pose_from_bvh((dir / "truth.bvh").string() + ":0"),
                          read_calibration(data / "batch" / "walk_0" / "calib.yaml"), options));
  std::filesystem::remove_all(dir);
}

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
  std::cout << "errors (mm):";
  for (double x : e) std::cout << " " << x;
  std::cout << "\n";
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

// c2f's levels and gradient search at a smaller size (120 × 90 of the 160 × 120 views: 56 % of the pixels),
// CMA-ES and the estimate's score at the working size: it still tracks the walk, deterministically,
// and the summary says which sizes it scored at.
TEST_F(TrackerTest, TracksWithCoarseStagesAtASmallerWorkingSize) {
  const auto coarse_job = [](const std::string& out) {
    TrackJob j = job(out);
    j.overlays = false;
    j.options.coarse_work_size = {120, 90};
    j.options.optimizer_options = {{"cma_generations", 6}, {"cma_population", 16}, {"cma_sigma", 0.1}, {"cma_coarse_generations", 3}};
    return j;
  };
  const TrackJob a = coarse_job("coarse_a");
  const nlohmann::json summary = run_track(a);
  EXPECT_EQ(summary["work_size"], nlohmann::json({160, 120}));
  EXPECT_EQ(summary["coarse_work_size"], nlohmann::json({120, 90}));
  const std::vector<double> e = errors_mm(a.out / "frames.jsonl", seq_->truth);
  const double mean = std::accumulate(e.begin(), e.end(), 0.0) / static_cast<double>(e.size());
  std::cout << "coarse stages: MPJPE " << mean << " mm\n";
  // The full-size search is at about 33 mm here; a coarse camera off by 3 pixels loses the track
  // (95 mm mean).
  EXPECT_LT(mean, 45.0);
  EXPECT_LT(*std::max_element(e.begin(), e.end()), 80.0);
  const TrackJob b = coarse_job("coarse_b");
  run_track(b);
  EXPECT_EQ(slurp(a.out / "motion.bvh"), slurp(b.out / "motion.bvh"));

  TrackJob larger = coarse_job("coarse_larger");
  larger.options.coarse_work_size = {320, 240};
  EXPECT_THROW(
      {
        try {
          run_track(larger);
        } catch (const Error& err) {
          EXPECT_NE(std::string(err.what()).find("coarse-work-size: 320x240 is larger than the working size 160x120"),
                    std::string::npos) << err.what();
          throw;
        }
      },
      Error);
  EXPECT_FALSE(std::filesystem::exists(larger.out));
  TrackJob apf = coarse_job("coarse_apf");
  apf.options.optimizer = "apf";
  apf.options.optimizer_options = nlohmann::json::object();
  EXPECT_THROW(run_track(apf), Error);
}

// Both backends track the same frames, and the tracks are compared (docs/tracking.md, "Embree
// against Vulkan"): their labels, counts and fixed-point Bhattacharyya coefficients agree to the
// bit, so every optimiser makes the same choices on both.
struct BackendTracks {
  std::vector<nlohmann::json> embree, vulkan;
};
BackendTracks track_on_both(const TrackJob& e, const TrackJob& v) {
  BackendTracks t;
  run_track(v);
  run_track(e);
  t.embree = read_jsonl(e.out / "frames.jsonl");
  t.vulkan = read_jsonl(v.out / "frames.jsonl");
  return t;
}

TEST_F(TrackerTest, EmbreeAndVulkanTrackTheSameFrames) {
  TrackJob e = job("embree"), v = job("vulkan", "vulkan");
  for (TrackJob* j : {&e, &v}) {
    j->overlays = false;
    j->options.scale = 0.5;
    j->frames.stop = seq_->empty_frames + 5;
  }
  BackendTracks t;
  try {
    t = track_on_both(e, v);
  } catch (const Error& err) {
    if (std::string(err.what()).find("vulkan") == std::string::npos) throw;
    GTEST_SKIP() << "no Vulkan device: " << err.what();
  }
  ASSERT_EQ(t.embree.size(), t.vulkan.size());
  EXPECT_NEAR(t.embree[0]["score"].get<double>(), t.vulkan[0]["score"].get<double>(), 0.02);
  EXPECT_LT(mpjpe_mm(markers_of(t.embree[0]), markers_of(t.vulkan[0])), 1e-9);
  // Issue 11's target is 1 mm; the backends' scores are bit-identical (render/bhattacharyya_fixed.hpp),
  // so the searches take the same path and the tracks agree exactly.
  for (std::size_t k = 1; k < t.embree.size(); ++k) {
    EXPECT_EQ(t.embree[k]["score"].get<double>(), t.vulkan[k]["score"].get<double>()) << "frame " << k;
    EXPECT_LT(mpjpe_mm(markers_of(t.embree[k]), markers_of(t.vulkan[k])), 1.0) << "frame " << k;
  }
}

class TrackerStateTest : public TrackerTest, public ::testing::WithParamInterface<bool> {};

TEST_P(TrackerStateTest, StateRestoredMidSequenceContinuesExactly) {
  TrackJob j = job("unused");
  j.options.fit_shape = GetParam();   // the fitted radii are part of the state
  std::vector<Camera> cameras = cameras_for_videos(j.calib, j.videos);
  const auto background = empty_backgrounds(j);
  const auto frames_at = [&](int index) { return frames_of(j, index); };
  const int first = seq_->empty_frames;
  Tracker whole(j.init, cameras, j.options);
  whole.initialise_background(background, BackgroundInit::Mean);
  whole.track(frames_at(first), first);
  whole.track(frames_at(first + 1), first + 1);
  const nlohmann::json saved = whole.state();
  const FrameRecord expected = whole.track(frames_at(first + 2), first + 2);

  Tracker resumed(j.init, cameras, j.options);
  resumed.restore(nlohmann::json::from_cbor(nlohmann::json::to_cbor(saved)));   // serialised: binary values stay binary
  EXPECT_EQ(resumed.state().dump(), saved.dump());
  EXPECT_THROW(resumed.score_pose(expected.channels), Error);   // no frame observed yet to score against
  const FrameRecord got = resumed.track(frames_at(first + 2), first + 2);
  EXPECT_EQ(got.channels, expected.channels);
  EXPECT_EQ(got.terms.total, expected.terms.total);
  EXPECT_EQ(got.renders, expected.renders);
  EXPECT_EQ(got.view_foreground, expected.view_foreground);   // from the labels the restore rendered
  EXPECT_EQ(resumed.state().dump(), whole.state().dump());

  EXPECT_THROW(resumed.restore(nlohmann::json{{"started", true}}), Error);
}
INSTANTIATE_TEST_SUITE_P(FitShape, TrackerStateTest, ::testing::Bool());

// A corrupt frame right after a resume (batch with on-bad-frame predict): predict() on a
// restored tracker gives the pose and labels an uninterrupted run predicts; with no frame
// observed since the restore it is not scored (null in frames.jsonl), and the next frame tracks
// exactly as in the uninterrupted run.
TEST_F(TrackerTest, PredictRightAfterRestore) {
  TrackJob j = job("unused");
  j.options.fit_shape = false;
  std::vector<Camera> cameras = cameras_for_videos(j.calib, j.videos);
  const auto background = empty_backgrounds(j);
  const auto frames_at = [&](int index) { return frames_of(j, index); };
  const int first = seq_->empty_frames;
  Tracker whole(j.init, cameras, j.options);
  whole.initialise_background(background, BackgroundInit::Mean);
  whole.track(frames_at(first), first);
  whole.track(frames_at(first + 1), first + 1);
  const nlohmann::json saved = whole.state();
  const FrameRecord expected = whole.predict(first + 2);
  const FrameRecord expected_next = whole.track(frames_at(first + 3), first + 3);

  Tracker resumed(j.init, cameras, j.options);
  resumed.restore(saved);
  const FrameRecord got = resumed.predict(first + 2);
  EXPECT_TRUE(expected.scored);
  EXPECT_FALSE(got.scored);
  EXPECT_EQ(got.channels, expected.channels);
  ASSERT_EQ(got.labels.size(), expected.labels.size());
  for (std::size_t v = 0; v < got.labels.size(); ++v) EXPECT_EQ(cv::countNonZero(got.labels[v] != expected.labels[v]), 0) << "view " << v;
  const nlohmann::json line = got.to_json(resumed.search_space());
  EXPECT_TRUE(line["score"].is_null());
  EXPECT_TRUE(line["terms"].is_null());
  EXPECT_EQ(line["termination"], "predicted (corrupt frame)");
  const FrameRecord next = resumed.track(frames_at(first + 3), first + 3);
  EXPECT_EQ(next.channels, expected_next.channels);
  EXPECT_EQ(next.terms.total, expected_next.terms.total);
}

// `truth`: the true pose scored against the frame and appearance model the search used. Each
// search starts from the truth (search_from_truth, the truth as the search's DOFs hold it) and
// scores at one working size, so the score it gave its start must be the truth's; the estimate
// scored that way must give back the search's own best score; frames.jsonl reports both.
TEST_F(TrackerTest, TruthIsScoredAsTheSearchScored) {
  TrackJob j = job("unused");
  j.options.search_from_truth = true;
  j.options.coarse_work_fraction = 0.0;   // a coarse stage would score the start at its own size
  std::vector<Camera> cameras = cameras_for_videos(j.calib, j.videos);
  const BvhFile truth = read_bvh(seq_->truth);
  const int first = seq_->empty_frames;
  Tracker t(j.init, cameras, j.options);
  t.initialise_background(empty_backgrounds(j), BackgroundInit::Mean);
  for (int k = 0; k < 3; ++k) {
    std::vector<double> x(static_cast<std::size_t>(t.search_space().dims));
    std::vector<double> start(static_cast<std::size_t>(t.skeleton().channel_count));
    t.pose_space().from_frame(truth.motion.frame(k), x);
    t.search_space().clamp(x);
    t.pose_space().to_frame(x, start);
    const FrameRecord r = t.track(frames_of(j, first + k), first + k, start);
    ASSERT_EQ(r.truth.has_value(), k > 0) << "frame " << k;   // the first frame is the given pose
    if (k == 0) continue;
    EXPECT_TRUE(std::isfinite(r.truth->total));
    EXPECT_EQ(r.truth->total, r.search.initial_score) << "frame " << k;
    EXPECT_EQ(r.truth_estimate->total, r.search.best_score) << "frame " << k;
    const nlohmann::json line = r.to_json(t.search_space());
    EXPECT_EQ(line["truth"]["score"].get<double>(), r.truth->total);
    EXPECT_EQ(line["truth"]["search_score"].get<double>(), r.search.best_score);
    EXPECT_EQ(line["truth"]["terms"]["model_pixels"], r.truth->model_pixels);
    EXPECT_EQ(line["truth"]["estimate_terms"]["model_pixels"], r.truth_estimate->model_pixels);
  }
}

// The estimate is rendered once per frame outside the search (FrameRecord::renders): that render
// gives its terms, the appearance update's labels, the overlay's labels (FrameRecord::labels) and
// the next frame's visibility test; a given truth is one render more, a predicted frame one. The
// first frame renders the given pose, the fitted body's labels and the estimate.
TEST_F(TrackerTest, RendersTheEstimateOncePerFrame) {
  const TrackJob j = job("unused");
  std::vector<Camera> cameras = cameras_for_videos(j.calib, j.videos);
  const BvhFile truth = read_bvh(seq_->truth);
  const int first = seq_->empty_frames;
  Tracker t(j.init, cameras, j.options);
  t.initialise_background(empty_backgrounds(j), BackgroundInit::Mean);
  for (int k = 0; k < 4; ++k) {
    const bool with_truth = k == 2;
    const FrameRecord r = k == 3 ? t.predict(first + k)
                                 : t.track(frames_of(j, first + k), first + k,
                                           with_truth ? truth.motion.frame(k) : std::span<const double>{});
    EXPECT_EQ(r.renders, k == 0 ? 3 : with_truth ? 2 : 1) << "frame " << k;
    EXPECT_EQ(r.to_json(t.search_space())["renders"].get<int>(), r.renders);
    if (with_truth) EXPECT_EQ(r.truth_estimate->total, r.terms.total);
    const std::vector<cv::Mat> labels = t.labels(r.channels);
    ASSERT_EQ(r.labels.size(), labels.size());
    for (std::size_t v = 0; v < labels.size(); ++v) {
      ASSERT_EQ(r.labels[v].size(), labels[v].size());
      EXPECT_EQ(cv::countNonZero(r.labels[v] != labels[v]), 0) << "frame " << k << ", view " << v;
    }
  }
}

// search_from_truth (track --search-from-truth): every searched frame's search starts from that
// frame's true pose with no velocity. The start is among the poses the search scores, so the
// estimate scores at least as high as the truth (here exactly representable in the search DOFs)
// as the search scored it; and since no frame inherits the last one's error, the errors stay at
// one frame's search from the truth instead of building up as a track's do. Roberts' one-pass
// search shows the difference (the default search's errors here barely build up at all).
TEST_F(TrackerTest, SearchFromTruthStartsEveryFrameAtTheTruth) {
  TrackJob j = job("unused");
  j.options.optimizer_options = {{"beam", 2}, {"passes", 1}, {"cma_generations", 0}};
  std::vector<Camera> cameras = cameras_for_videos(j.calib, j.videos);
  const BvhFile truth = read_bvh(seq_->truth);
  const int first = seq_->empty_frames;
  // Mean marker error (mm) of the searched frames, tracked as usual or from the truth.
  const auto run = [&](bool from_truth) {
    TrackerOptions options = j.options;
    options.search_from_truth = from_truth;
    Tracker t(j.init, cameras, options);
    t.initialise_background(empty_backgrounds(j), BackgroundInit::Mean);
    const PoseSpace& pose = t.pose_space();
    double total = 0.0;
    for (int k = 0; k < seq_->frames; ++k) {
      // The truth as the search space holds it: its DOFs' values, the other channels at the base.
      std::vector<double> x(static_cast<std::size_t>(t.search_space().dims));
      std::vector<double> start(static_cast<std::size_t>(t.skeleton().channel_count));
      pose.from_frame(truth.motion.frame(k), x);
      t.search_space().clamp(x);
      pose.to_frame(x, start);
      const FrameRecord r = t.track(frames_of(j, first + k), first + k, start);
      if (k == 0) continue;
      if (from_truth) EXPECT_GE(r.search.best_score, r.truth->total) << "frame " << k;
      const std::vector<glm::dvec3> true_markers = humaneva_markers(t.skeleton(), t.body(), truth.motion.frame(k));
      double sum = 0.0;
      for (std::size_t m = 0; m < true_markers.size(); ++m) sum += glm::length(r.markers[m] - true_markers[m]);
      total += 1000.0 * sum / static_cast<double>(true_markers.size());
    }
    return total / (seq_->frames - 1);
  };
  const double tracked = run(false), from_truth = run(true);
  std::cout << "mean error of the searched frames: tracked " << tracked << " mm, searched from the truth " << from_truth
            << " mm\n";
  EXPECT_LT(from_truth, 0.6 * tracked);

  j.options.search_from_truth = true;

  Tracker without(j.init, cameras, j.options);
  without.initialise_background(empty_backgrounds(j), BackgroundInit::Mean);
  without.track(frames_of(j, first), first);
  EXPECT_THROW(without.track(frames_of(j, first + 1), first + 1), Error);
}

// Keypoints where the true pose's model keypoints project (what a perfect detector would give),
// with a more confident second person beside the walker in every view: the tracker follows the
// one nearest its estimate, the keypoint term is recorded, and the search lands nearer the truth
// than without keypoints.
TEST_F(TrackerTest, KeypointsPullTheSearchToTheTruth) {
  TrackJob j = job("unused");
  std::vector<Camera> cameras = cameras_for_videos(j.calib, j.videos);
  const BvhFile truth = read_bvh(seq_->truth);
  const int first = seq_->empty_frames;
  const auto run = [&](bool keypoints) {
    Tracker t(j.init, cameras, j.options);
    t.initialise_background(empty_backgrounds(j), BackgroundInit::Mean);
    const KeypointModel model = default_keypoint_model(t.skeleton(), t.body(), j.init.frame);
    double total = 0.0;
    for (int k = 0; k < seq_->frames; ++k) {
      if (keypoints) {
        const auto points = model_keypoints(t.skeleton(), t.body(), model, truth.motion.frame(k));
        std::vector<KeypointFrame> detections(cameras.size());
        for (std::size_t v = 0; v < cameras.size(); ++v) {
          KeypointSet walker, decoy;
          for (int p = 0; p < kCocoKeypointCount; ++p) {
            const glm::dvec2 uv = cameras[v].project_distorted(points[static_cast<std::size_t>(p)]);
            walker[static_cast<std::size_t>(p)] = {static_cast<float>(uv.x - 0.5), static_cast<float>(uv.y - 0.5), 0.8f};
            decoy[static_cast<std::size_t>(p)] = {walker[static_cast<std::size_t>(p)].x + 40.0f, walker[static_cast<std::size_t>(p)].y, 0.95f};
          }
          detections[v].people = {decoy, walker};
        }
        t.set_keypoints(detections);
      }
      const FrameRecord r = t.track(frames_of(j, first + k), first + k);
      const nlohmann::json line = r.to_json(t.search_space());
      EXPECT_TRUE(line["terms"].contains("keypoint"));
      if (keypoints) {
        EXPECT_LT(r.terms.keypoint, 0.0) << "frame " << k;
        EXPECT_LT(r.terms.keypoint_cost, 0.5) << "frame " << k;   // on the walker: the decoy would cost about 1
      } else {
        EXPECT_EQ(r.terms.keypoint, 0.0);
      }
      if (k == 0) continue;
      total += mpjpe_mm(r.markers, humaneva_markers(t.skeleton(), t.body(), truth.motion.frame(k)));
    }
    return total / (seq_->frames - 1);
  };
  const double without = run(false), with = run(true);
  std::cout << "mean error of the searched frames: " << without << " mm without keypoints, " << with << " mm with\n";
  EXPECT_LT(with, 0.85 * without);
}

// The likelihood, not the search, is what the tracker climbs: the true pose of each frame must
// outscore the pose the search starts from (the previous frame's).
TEST_F(TrackerTest, TruePoseOutscoresThePreviousPose) {
  const TrackJob j = job("unused");
  std::vector<Camera> cameras = cameras_for_videos(j.calib, j.videos);
  const auto background = empty_backgrounds(j);
  const BvhFile truth = read_bvh(seq_->truth);
  const int first = seq_->empty_frames;
  Tracker t(j.init, cameras, j.options);
  t.initialise_background(background, BackgroundInit::Mean);
  for (int k = 0; k < 3; ++k) {
    t.track(frames_of(j, first + k), first + k);
    if (k == 0) continue;
    const std::vector<double> now(truth.motion.frame(k).begin(), truth.motion.frame(k).end());
    const std::vector<double> before(truth.motion.frame(k - 1).begin(), truth.motion.frame(k - 1).end());
    EXPECT_GT(t.score_pose(now).total, t.score_pose(before).total + 0.1) << "frame " << k;
  }
}

}  // namespace
}  // namespace hypotrack::track_test

