// track, eval and reproject as a user runs them on a short synthetic walk: track writes
// markers.trc (the markers of frames.jsonl, which eval reads back at 0 mm), and reproject of the
// track against keypoints projected from the track's own motion and fitted body is 0 % in every
// camera.
#include <gtest/gtest.h>

#include <fmt/format.h>

#include <nlohmann/json.hpp>

#include "cli/sequence_cli_fixture.hpp"
#include "hypotrack/eval/tracked.hpp"
#include "hypotrack/io/bvh.hpp"
#include "hypotrack/io/calibration.hpp"
#include "hypotrack/io/trc.hpp"
#include "hypotrack/keypoints/model_keypoints.hpp"

namespace hypotrack::cli_test {
namespace {

class ReprojectCli : public SequenceCliTest<2, 3> {
protected:
  static void SetUpTestSuite() { make_sequence("hypotrack_reproject_cli"); }
};

TEST_F(ReprojectCli, TrackWritesMarkersTrcAndReprojectsOntoItsOwnKeypoints) {
  const auto out = dir_ / "out";
  const auto r = run(fmt::format("track --video {} {} --calib {} --init-bvh {}:0 --frames {}:{} --empty-frames {} --backend embree "
                                 "--keypoints none --optimizer apf --hypotheses 20 --work-size 80x60 --no-overlays --json --out {}",
                                 quoted(seq_->videos[0]), quoted(seq_->videos[1]), quoted(seq_->calib), quoted(seq_->truth),
                                 seq_->empty_frames, seq_->empty_frames + seq_->frames, seq_->empty_frames, quoted(out)));
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_NE(nlohmann::json::parse(r.out)["outputs"].dump().find("markers.trc"), std::string::npos);
  const TrcData trc = read_trc(out / "markers.trc");
  ASSERT_EQ(static_cast<int>(trc.frames.size()), seq_->frames);
  EXPECT_EQ(trc.frames.front(), seq_->empty_frames);
  EXPECT_EQ(trc.markers.size(), 15u);
  const auto eval = run(fmt::format("eval --truth {} --estimate {} --plot {} --json", quoted(out / "frames.jsonl"),
                                    quoted(out / "markers.trc"), quoted(dir_ / "eval.png")));
  ASSERT_EQ(eval.rc, 0) << eval.err;
  EXPECT_LT(nlohmann::json::parse(eval.out)["mpjpe_mm"].get<double>(), 1e-6);

  // Keypoints of the tracked motion itself, on the body it tracked with (the shape fit's), in
  // both cameras.
  const BvhFile motion = read_bvh(out / "motion.bvh");
  const TrackedSetup setup = tracked_setup(out / "summary.json");
  ASSERT_FALSE(setup.shape.is_null());
  const BodyModel body = tracked_body(motion.skeleton, setup.body, setup.shape, out / "summary.json");
  const KeypointModel model = default_keypoint_model(motion.skeleton, body, motion.motion.frame(0));
  const std::vector<Camera> cameras = read_calibration(seq_->calib);
  for (std::size_t v = 0; v < cameras.size(); ++v) {
    std::filesystem::create_directories(openpose_json_path(dir_ / "kp", static_cast<int>(v) + 1, 0).parent_path());
    for (int f = 0; f < seq_->empty_frames + seq_->frames; ++f) {
      std::vector<KeypointSet> people;
      if (f >= seq_->empty_frames) {
        const auto world = model_keypoints(motion.skeleton, body, model, motion.motion.frame(f - seq_->empty_frames));
        KeypointSet person{};
        for (std::size_t k = 0; k < world.size(); ++k) {
          const glm::dvec2 p = cameras[v].project_distorted(world[k]) - glm::dvec2(0.5);
          person[k] = {static_cast<float>(p.x), static_cast<float>(p.y), 0.8f};
        }
        people.push_back(person);
      }
      write_openpose_json(openpose_json_path(dir_ / "kp", static_cast<int>(v) + 1, f), people);
    }
  }
  const auto reproject = run(fmt::format("reproject --track {} --keypoints {} --calib {} --json", quoted(out), quoted(dir_ / "kp"),
                                         quoted(seq_->calib)));
  ASSERT_EQ(reproject.rc, 0) << reproject.err;
  const auto j = nlohmann::json::parse(reproject.out);
  ASSERT_EQ(j["cameras"].size(), 2u);
  EXPECT_EQ(j["count"], 2 * 17 * seq_->frames);
  EXPECT_LT(j["p90_pct"].get<double>(), 1e-3);
  EXPECT_EQ(j["cameras"][1]["keypoints"]["left_wrist"]["count"], seq_->frames);
  const auto text = run(fmt::format("reproject --track {} --keypoints {} --calib {} --camera 2", quoted(out), quoted(dir_ / "kp"),
                                    quoted(seq_->calib)));
  ASSERT_EQ(text.rc, 0) << text.err;
  EXPECT_NE(text.out.find("cam2 '"), std::string::npos) << text.out;
  EXPECT_NE(text.out.find("left_wrist"), std::string::npos) << text.out;
  EXPECT_NE(text.out.find("all cameras: median 0.00 %"), std::string::npos) << text.out;
}

}  // namespace
}  // namespace hypotrack::cli_test
