// hypotrack track as a user runs it: a short synthetic walk tracked with --json, and bad input
// refused with a one-line reason and no output folder.
#include <gtest/gtest.h>

#include <cstring>
#include <fmt/format.h>
#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "hypotrack/batch/track_runner.hpp"
#include "hypotrack/io/frames.hpp"
#include "hypotrack/keypoints/keypoints.hpp"
#include "sequence_cli_fixture.hpp"

namespace hypotrack::cli_test {
namespace {

class TrackCli : public SequenceCliTest<2, 3> {
protected:
  static void SetUpTestSuite() { make_sequence("hypotrack_track_cli"); }
  // Everything but the output folder. The keypoint cue is off but where a test gives it: the
  // detector has its own tests, and the image cues' tests do not wait for it.
  std::string args(const std::string& extra = "", const std::string& keypoints = "--keypoints none") const {
    return fmt::format("track --video {} {} --calib {} --init-bvh {}:0 --frames {}:{} --empty-frames {} --backend embree {} {}",
                       quoted(seq_->videos[0]), quoted(seq_->videos[1]), quoted(seq_->calib), quoted(seq_->truth),
                       seq_->empty_frames, seq_->empty_frames + seq_->frames, seq_->empty_frames, keypoints, extra);
  }
};

// By default track runs MoveNet in every view and frame (--keypoints detect), scores the
// keypoint term and writes the detections as the keypoints command does; the same folder given
// back as --keypoints DIR is read, and scores the same terms; a folder without the range's
// frames is refused.
TEST_F(TrackCli, KeypointsDetectedByDefaultOrRead) {
  const std::string common = "--optimizer pso --hypotheses 8 --work-size 80x60 --no-fit-shape --no-overlays --json --out ";
  const auto detected = dir_ / "kp_detect";
  const auto r = run(args("--keypoint-model lightning " + common + quoted(detected), ""));
  ASSERT_EQ(r.rc, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["keypoints"], "detect");
  EXPECT_EQ(j["keypoint_model"], "lightning");
  EXPECT_GT(j["ms"]["keypoints"].get<double>(), 0.0);
  for (int v = 1; v <= 2; ++v)
    for (int f = seq_->empty_frames; f < seq_->empty_frames + seq_->frames; ++f)
      EXPECT_TRUE(std::filesystem::exists(openpose_json_path(detected / "keypoints", v, f))) << v << " " << f;
  const auto lines = track_test::read_jsonl(detected / "frames.jsonl");
  ASSERT_EQ(static_cast<int>(lines.size()), seq_->frames);
  for (const auto& line : lines) EXPECT_LT(line["terms"]["keypoint"].get<double>(), 0.0) << line["frame"];

  const auto read = dir_ / "kp_read";
  const auto again = run(args(common + quoted(read), "--keypoints " + quoted(detected / "keypoints")));
  ASSERT_EQ(again.rc, 0) << again.err;
  const auto read_lines = track_test::read_jsonl(read / "frames.jsonl");
  ASSERT_EQ(read_lines.size(), lines.size());
  for (std::size_t k = 0; k < lines.size(); ++k)
    EXPECT_EQ(read_lines[k]["terms"]["keypoint"], lines[k]["terms"]["keypoint"]) << k;
  EXPECT_FALSE(std::filesystem::exists(read / "keypoints"));

  // One view's last frame taken away.
  const auto partial = dir_ / "kp_partial";
  std::filesystem::copy(detected / "keypoints", partial, std::filesystem::copy_options::recursive);
  const int last = seq_->empty_frames + seq_->frames - 1;
  std::filesystem::remove(openpose_json_path(partial, 2, last));
  const auto missing = run(args(common + quoted(dir_ / "kp_short"), "--keypoints " + quoted(partial)));
  EXPECT_EQ(missing.rc, 1);
  EXPECT_NE(missing.err.find("cam2: no keypoints of frame " + std::to_string(last)), std::string::npos) << missing.err;
  EXPECT_FALSE(std::filesystem::exists(dir_ / "kp_short"));
}

TEST_F(TrackCli, TracksWithJsonSummary) {
  const auto out = dir_ / "out";
  const auto r = run(args("--optimizer apf --hypotheses 40 --work-size 80x60 --fit-shape --json --out " + quoted(out)));
  ASSERT_EQ(r.rc, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["frames"], seq_->frames);
  EXPECT_EQ(j["optimizer"], "apf");
  EXPECT_EQ(j["work_size"], nlohmann::json::array({80, 60}));
  EXPECT_EQ(j["root_pivot"], 0.0);
  EXPECT_EQ(j["search_from_truth"], false);
  EXPECT_GT(j["hypotheses"].get<long long>(), 0);
  EXPECT_GT(j["peak_rss_mib"].get<double>(), 0.0);
  const batch::RunOptions defaults;
  batch::visit_run_options(defaults, [&](const OptionField& f, const auto&) {
    EXPECT_TRUE(j.contains(f.summary_key())) << "summary.json lacks " << f.summary_key();
  });
  EXPECT_EQ(j["shape_fit"]["shape"].size(), 15u);
  EXPECT_GE(j["shape_fit"]["iou_after"].get<double>(), j["shape_fit"]["iou_before"].get<double>());
  EXPECT_EQ(r.err.find("track ["), std::string::npos) << "no progress bar under --json";
  const auto lines = track_test::read_jsonl(out / "frames.jsonl");
  ASSERT_EQ(static_cast<int>(lines.size()), seq_->frames);
  EXPECT_EQ(lines[1]["frame"], seq_->empty_frames + 1);
  EXPECT_EQ(lines[1]["markers"].size(), 15u);
  EXPECT_TRUE(lines[1]["markers"].contains("pelvis"));
  EXPECT_EQ(lines[1]["dofs"].size(), 22u);
  EXPECT_TRUE(std::filesystem::exists(out / "overlay_cam2.mp4"));
  // The human run shows the progress bar; it also runs c2f's CMA-ES stage with the root pivot.
  const auto human = run(args("--optimizer c2f --optimizer-options "
                              "'{\"samples_per_dof\":2,\"beam\":1,\"gradient_iterations\":1,\"cma_generations\":2}' "
                              "--root-pivot 0.5 --work-size 80x60 --no-overlays --out " + quoted(dir_ / "h")));
  ASSERT_EQ(human.rc, 0) << human.err;
  EXPECT_NE(human.err.find("frames/s"), std::string::npos) << human.err;
  EXPECT_NE(human.out.find("track: 3 frames"), std::string::npos) << human.out;
  const auto c2f = track_test::read_jsonl(dir_ / "h" / "frames.jsonl");
  ASSERT_EQ(static_cast<int>(c2f.size()), seq_->frames);
  EXPECT_EQ(c2f[1]["search"]["cma"]["generations"], 2);
  EXPECT_GE(c2f[1]["search"]["cma"]["gain"].get<double>(), 0.0);
}

// --cameras: a subset of the calibration, by name or number, one video each; silhouette-iou reads
// the subset back from summary.json.
TEST_F(TrackCli, TracksASubsetOfTheCalibrationsCameras) {
  const auto track = [&](const std::string& cameras, const std::filesystem::path& out) {
    return run(fmt::format("track --video {} --calib {} --cameras {} --init-bvh {}:0 --frames {}:{} --empty-frames {} "
                           "--backend embree --keypoints none --optimizer pso --hypotheses 8 --work-size 80x60 --json --out {}",
                           quoted(seq_->videos[1]), quoted(seq_->calib), cameras, quoted(seq_->truth), seq_->empty_frames,
                           seq_->empty_frames + seq_->frames, seq_->empty_frames, quoted(out)));
  };
  const auto by_name = track("cam2", dir_ / "by_name");
  ASSERT_EQ(by_name.rc, 0) << by_name.err;
  const auto j = nlohmann::json::parse(by_name.out);
  EXPECT_EQ(j["views"], 1);
  EXPECT_EQ(j["cameras"], nlohmann::json::array({"cam2"}));
  EXPECT_TRUE(std::filesystem::exists(dir_ / "by_name" / "overlay_cam1.mp4"));
  EXPECT_FALSE(std::filesystem::exists(dir_ / "by_name" / "overlay_cam2.mp4"));
  // The same camera by number tracks the same: camera 2's video against camera 2's calibration.
  const auto by_number = track("2", dir_ / "by_number");
  ASSERT_EQ(by_number.rc, 0) << by_number.err;
  EXPECT_EQ(slurp(dir_ / "by_name" / "motion.bvh"), slurp(dir_ / "by_number" / "motion.bvh"));
  // Camera 1's calibration with camera 2's video is another track (the selection is not ignored).
  ASSERT_EQ(track("1", dir_ / "wrong").rc, 0);
  EXPECT_NE(slurp(dir_ / "by_name" / "motion.bvh"), slurp(dir_ / "wrong" / "motion.bvh"));
  const auto iou = run(fmt::format("silhouette-iou --track {} --video {} --calib {} --work-size 80x60 --json",
                                   quoted(dir_ / "by_name"), quoted(seq_->videos[1]), quoted(seq_->calib)));
  ASSERT_EQ(iou.rc, 0) << iou.err;
  const auto views = nlohmann::json::parse(iou.out)["views"];
  ASSERT_EQ(views.size(), 1u);
  EXPECT_EQ(views[0]["name"], "cam2");
  // Refused with one line and nothing left: no such camera, a camera twice, a video count that
  // does not match the selection.
  const auto out = dir_ / "refused";
  EXPECT_NE(expect_failure(args("--cameras cam7 --out " + quoted(out)), out).find("no camera 'cam7' (its cameras: cam1, cam2"),
            std::string::npos);
  EXPECT_NE(expect_failure(args("--cameras 2,cam2 --out " + quoted(out)), out).find("camera 'cam2' is selected twice"),
            std::string::npos);
  EXPECT_NE(expect_failure(args("--cameras 1 --out " + quoted(out)), out).find("1 camera selected but 2 videos"),
            std::string::npos);
}

// --search-from-truth with --truth (frame k of the file = video frame k): summary.json says so,
// and every searched frame scores the truth; without --truth it is refused (docs/errors.md).
TEST_F(TrackCli, SearchesFromTheTruthWhenAsked) {
  BvhFile truth = read_bvh(seq_->truth);   // the tracked frames only: pad it with the empty frames'
  const std::vector<double> first(truth.motion.frame(0).begin(), truth.motion.frame(0).end());
  for (int k = 0; k < seq_->empty_frames; ++k) truth.motion.values.insert(truth.motion.values.begin(), first.begin(), first.end());
  truth.motion.frame_count += seq_->empty_frames;
  const auto padded = dir_ / "truth_by_video_frame.bvh";
  write_bvh(padded, truth);
  const auto out = dir_ / "from_truth";
  const auto r = run(args("--optimizer pso --hypotheses 8 --work-size 80x60 --search-from-truth --truth " + quoted(padded) +
                          " --json --out " + quoted(out)));
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out)["search_from_truth"], true);
  const auto lines = track_test::read_jsonl(out / "frames.jsonl");
  ASSERT_EQ(static_cast<int>(lines.size()), seq_->frames);
  for (std::size_t k = 1; k < lines.size(); ++k) EXPECT_TRUE(lines[k].contains("truth")) << "frame " << k;
}

// The accuracy floor of the tracker's 22 DOFs (the oracle of docs/eval.md): the truth fitted to
// its own markers with every other channel at the first tracked frame's values.
TEST_F(TrackCli, EvalOracleFitsTheTruthInTheTrackersSpace) {
  const auto plot = dir_ / "oracle.png";
  // This truth.bvh holds the tracked frames only (the tracks start at its frame 0).
  const auto r = run(fmt::format("eval --truth {} --oracle 0 --plot {} --json", quoted(seq_->truth), quoted(plot)));
  ASSERT_EQ(r.rc, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["frames"], seq_->frames);
  EXPECT_EQ(j["oracle"]["base_frame"], 0);
  std::cout << "oracle: " << j["mpjpe_mm"] << " mm fitted, " << j["oracle"]["unfitted_mpjpe_mm"] << " mm with the truth's own DOFs\n";
  EXPECT_LT(j["mpjpe_mm"].get<double>(), 10.0);
  EXPECT_LE(j["mpjpe_mm"].get<double>(), j["oracle"]["unfitted_mpjpe_mm"].get<double>());
  EXPECT_TRUE(std::filesystem::exists(plot));
  EXPECT_NE(expect_failure(fmt::format("eval --truth {} --oracle 9999", quoted(seq_->truth))).find("--oracle 9999"), std::string::npos);
  expect_failure(fmt::format("eval --truth {} --oracle 0 --estimate {}", quoted(seq_->truth), quoted(seq_->truth)));
  EXPECT_NE(expect_failure(fmt::format("eval --truth {}", quoted(seq_->truth))).find("--estimate or --oracle"), std::string::npos);
}

// Without --empty-frames the background starts from the clip's temporal median. Over the suite's
// clip, which opens with empty frames, that median is the empty scene: no warning. A clip with
// the person in every frame makes the median hold them, and the first pose's silhouette is then
// mostly not foreground: one warning that says why and what to give.
TEST_F(TrackCli, WarnsWhenTheMedianBackgroundHoldsThePerson) {
  const auto median = [&](const track_test::SyntheticSequence& s, int first, const std::string& out) {
    return run(fmt::format("track --video {} {} --calib {} --init-bvh {}:0 --frames {}:{} --backend embree --keypoints none "
                           "--work-size 80x60 --optimizer c2f --optimizer-options '{{\"samples_per_dof\":2,\"beam\":1,\"gradient_iterations\":1}}' "
                           "--no-overlays --json --out {}",
                           quoted(s.videos[0]), quoted(s.videos[1]), quoted(s.calib), quoted(s.truth), first,
                           first + s.frames, quoted(dir_ / out)));
  };
  const std::string warning = "little of the model is foreground";
  const auto clean = median(*seq_, seq_->empty_frames, "clean");
  ASSERT_EQ(clean.rc, 0) << clean.err;
  EXPECT_EQ(clean.err.find(warning), std::string::npos) << clean.err;

  const auto held = track_test::make_synthetic_sequence(dir_ / "held", 2, 5, 160, 120, 700, 4, 0);
  const auto r = median(held, 0, "held_out");
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_NE(r.err.find(warning), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("--empty-frames N"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find(warning), r.err.rfind(warning)) << "one warning: " << r.err;

  // A person who hardly moves (three frames 1/120 s apart) is all median: the first frame's
  // one-line refusal says why.
  const auto still = track_test::make_synthetic_sequence(dir_ / "still", 2, 3, 160, 120, 700, 1, 0);
  const auto refused = median(still, 0, "still_out");
  EXPECT_NE(refused.rc, 0);
  EXPECT_NE(refused.err.find("is not visible in camera"), std::string::npos) << refused.err;
  EXPECT_NE(refused.err.find("temporal median, which holds a person who stays"), std::string::npos) << refused.err;
  EXPECT_FALSE(std::filesystem::exists(dir_ / "still_out"));
}

// --body: the tracker's parts, radii, DOFs and limits from a mapping file. The built-in mapping
// given as a file tracks to the same bytes; fatter primitives change what the scorer sees; the
// file's limits bound an --init POSE.json; a file that is no mapping is refused with no output.
TEST_F(TrackCli, TracksWithTheBodyMappingGiven) {
  const std::string builtin = slurp(std::filesystem::path(HYPOTRACK_DATA_DIR) / "body" / "3dsmax.yaml");
  const auto edited = [&](const std::string& from, const std::string& to) {
    std::string text = builtin;
    const auto at = text.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return at == std::string::npos ? text : text.replace(at, from.size(), to);
  };
  // The mapping's own shapes (no fit to the first frame, which would make both bodies the same).
  const std::string common = "--optimizer pso --hypotheses 8 --work-size 80x60 --no-fit-shape --no-overlays --json --out ";
  const auto plain = run(args(common + quoted(dir_ / "plain")));
  const auto same = run(args("--body " + quoted(write("same.yaml", builtin)) + " " + common + quoted(dir_ / "same")));
  const auto wide = run(args("--body " + quoted(write("wide.yaml", edited("radius0: [0.15, 0.10]", "radius0: [0.30, 0.20]"))) + " " +
                             common + quoted(dir_ / "wide")));
  ASSERT_EQ(plain.rc, 0) << plain.err;
  ASSERT_EQ(same.rc, 0) << same.err;
  ASSERT_EQ(wide.rc, 0) << wide.err;
  EXPECT_TRUE(nlohmann::json::parse(plain.out)["body"].is_null());
  EXPECT_EQ(nlohmann::json::parse(same.out)["body"], (dir_ / "same.yaml").string());
  EXPECT_EQ(slurp(dir_ / "same" / "motion.bvh"), slurp(dir_ / "plain" / "motion.bvh"));
  // The given first pose's record: the doubled torso covers more pixels (measured 631 against 553).
  const auto first = [&](const char* run_dir) { return track_test::read_jsonl(dir_ / run_dir / "frames.jsonl").front(); };
  EXPECT_GT(first("wide")["terms"]["model_pixels"].get<double>(), 1.1 * first("plain")["terms"]["model_pixels"].get<double>());

  const auto stiff = write("stiff.yaml", edited("{joint: LeftKnee, hinge: [0.939693, 0.342020, 0], limits: [-10, 160]}",
                                                "{joint: LeftKnee, hinge: [0.939693, 0.342020, 0], limits: [-10, 5]}"));
  const auto bent = write("bent.json", R"({"dofs": {"LeftKnee.hinge": 20}})");
  const auto from_json = [&](const std::filesystem::path& body, const std::filesystem::path& out) {
    return fmt::format("track --video {} {} --calib {} --init {} --skeleton {} --body {} --frames {}:{} --empty-frames {} "
                       "--backend embree --keypoints none {}{}",
                       quoted(seq_->videos[0]), quoted(seq_->videos[1]), quoted(seq_->calib), quoted(bent), quoted(seq_->truth),
                       quoted(body), seq_->empty_frames, seq_->empty_frames + 1, seq_->empty_frames, common, quoted(out));
  };
  EXPECT_EQ(run(from_json(dir_ / "same.yaml", dir_ / "bent_ok")).rc, 0);
  EXPECT_NE(expect_failure(from_json(stiff, dir_ / "bent"), dir_ / "bent").find("LeftKnee.hinge = 20 is outside its limits [-10, 5]"),
            std::string::npos);
  EXPECT_NE(expect_failure(args("--body " + quoted(write("bad.yaml", "parts: 3\n")) + " --out " + quoted(dir_ / "bad")), dir_ / "bad")
                .find("bad.yaml"),
            std::string::npos);
}

// --background: the empty scene from separate sources, one per view. The clip's own empty frames
// written out as one image folder per view give the background --empty-frames learns from them,
// so the same motion at the same threshold, as do the clip's videos with FILE:A:B; no median warning; the threshold defaults to
// k_scene_foreground_threshold; the wrong count, both options, or an image of another size are
// refused in one line with no output.
TEST_F(TrackCli, LearnsTheBackgroundFromTheEmptySceneGiven) {
  std::vector<std::string> scenes;
  for (std::size_t v = 0; v < seq_->videos.size(); ++v) {
    const auto folder = dir_ / fmt::format("scene{}", v + 1);
    std::filesystem::create_directories(folder);
    VideoReader reader(seq_->videos[v]);
    cv::Mat frame;
    while (reader.next_index() < seq_->empty_frames && reader.read(frame))
      ASSERT_TRUE(cv::imwrite((folder / fmt::format("{:03}.png", reader.next_index() - 1)).string(), frame));
    scenes.push_back(quoted(folder));
  }
  const auto track = [&](const std::string& background, const std::string& out_name) {
    return fmt::format("track --video {} {} --calib {} --init-bvh {}:0 --frames {}:{} --backend embree --keypoints none {} "
                       "--optimizer pso --hypotheses 8 --work-size 80x60 --no-overlays --json --out {}",
                       quoted(seq_->videos[0]), quoted(seq_->videos[1]), quoted(seq_->calib), quoted(seq_->truth),
                       seq_->empty_frames, seq_->empty_frames + seq_->frames, background, quoted(dir_ / out_name));
  };
  const std::string both_scenes = "--background " + scenes[0] + " " + scenes[1];
  const auto empty = run(track(fmt::format("--empty-frames {}", seq_->empty_frames), "empty"));
  const auto scene = run(track(both_scenes + " --foreground-threshold 3.5", "scene"));
  const auto scene_default = run(track(both_scenes, "scene_default"));
  ASSERT_EQ(empty.rc, 0) << empty.err;
  ASSERT_EQ(scene.rc, 0) << scene.err;
  ASSERT_EQ(scene_default.rc, 0) << scene_default.err;
  EXPECT_TRUE(slurp(dir_ / "scene" / "motion.bvh") == slurp(dir_ / "empty" / "motion.bvh")) << "same background, same track";
  // FILE:A:B takes those frames of a video: here the clip's own empty frames again.
  const auto ranged = run(track(fmt::format("--background {0}:0:{2} {1}:0:{2} --foreground-threshold 3.5", seq_->videos[0].string(),
                                            seq_->videos[1].string(), seq_->empty_frames),
                                "ranged"));
  ASSERT_EQ(ranged.rc, 0) << ranged.err;
  EXPECT_TRUE(slurp(dir_ / "ranged" / "motion.bvh") == slurp(dir_ / "empty" / "motion.bvh")) << "FILE:A:B";
  EXPECT_NE(expect_failure(track(fmt::format("--background {0}:0:500 {0}:0:500", seq_->videos[0].string()), "past"), dir_ / "past")
                .find("background: " + seq_->videos[0].string() + ":0:500: the range runs to frame 500, but the source has"),
            std::string::npos);
  EXPECT_EQ(scene.err.find("temporal median"), std::string::npos) << scene.err;
  EXPECT_EQ(nlohmann::json::parse(scene.out)["background"].size(), 2u);
  EXPECT_TRUE(nlohmann::json::parse(empty.out)["background"].is_null());
  // A scene recorded apart gets the higher threshold unless one is given.
  EXPECT_EQ(nlohmann::json::parse(scene_default.out)["foreground_threshold"], TrackerOptions::k_scene_foreground_threshold);
  EXPECT_EQ(nlohmann::json::parse(empty.out)["foreground_threshold"], 3.5);

  EXPECT_NE(expect_failure(track("--background " + scenes[0], "one"), dir_ / "one").find("1 empty-scene source for 2 views"),
            std::string::npos);
  EXPECT_NE(expect_failure(track("--empty-frames 2 --background " + scenes[0] + " " + scenes[1], "both"), dir_ / "both")
                .find("not both"),
            std::string::npos);
  const auto small = dir_ / "small.png";
  ASSERT_TRUE(cv::imwrite(small.string(), cv::Mat(10, 10, CV_8UC3, cv::Scalar(90, 90, 90))));
  EXPECT_NE(expect_failure(track("--background " + scenes[0] + " " + quoted(small), "small"), dir_ / "small")
                .find("background: " + small.string()),
            std::string::npos);
}

TEST_F(TrackCli, BadInputIsRefusedWithNoOutput) {
  const auto out = dir_ / "out";
  const std::string o = " --out " + quoted(out);
  // One video for a two-camera calibration.
  EXPECT_NE(expect_failure(fmt::format("track --video {} --calib {} --init-bvh {}:0{}", quoted(seq_->videos[0]),
                                       quoted(seq_->calib), quoted(seq_->truth), o),
                           out)
                .find("2 cameras but 1 videos"),
            std::string::npos);
  // Videos of different lengths.
  const auto short_dir = dir_ / "short";
  const auto shorter = track_test::make_synthetic_sequence(short_dir, 1, 1);
  EXPECT_NE(expect_failure(fmt::format("track --video {} {} --calib {} --init-bvh {}:0{}", quoted(seq_->videos[0]),
                                       quoted(shorter.videos[0]), quoted(seq_->calib), quoted(seq_->truth), o),
                           out)
                .find("frames, but"),
            std::string::npos);
  // An initial pose of another skeleton.
  EXPECT_NE(expect_failure(args("--skeleton " + quoted(sample("cmu_01_01_forward_jumps.bvh")) + o), out).find("initial pose"),
            std::string::npos);
  // Initial poses from JSON: the wrong size, out of limits, seen by no camera.
  const auto init_json_failure = [&](const char* name, const char* text) {
    return expect_failure(fmt::format("track --video {} {} --calib {} --init {} --skeleton {}{}", quoted(seq_->videos[0]),
                                      quoted(seq_->videos[1]), quoted(seq_->calib), quoted(write(name, text)),
                                      quoted(seq_->truth), o),
                          out);
  };
  EXPECT_NE(init_json_failure("short.json", R"({"channels": [1, 2]})").find("channel values"), std::string::npos);
  EXPECT_NE(init_json_failure("bent.json", R"({"dofs": {"LeftKnee.hinge": 200}})").find("outside its limits"),
            std::string::npos);
  EXPECT_NE(init_json_failure("away.json", R"({"dofs": {"Hips.Xposition": 5000}})").find("not in view of camera 1"),
            std::string::npos);
  // A root pivot off the torso's axis.
  EXPECT_NE(expect_failure(args("--root-pivot 1.5" + o), out).find("root-pivot: 1.5 must be in [0, 1]"), std::string::npos);
  // Unknown optimiser, a frame range outside the videos, an output that exists.
  expect_failure(args("--optimizer gradient" + o), out);
  expect_failure(fmt::format("track --video {} {} --calib {} --init-bvh {}:0 --frames 500:600{}", quoted(seq_->videos[0]),
                             quoted(seq_->videos[1]), quoted(seq_->calib), quoted(seq_->truth), o),
                 out);
  // A true motion of another skeleton, or without the tracked video frames (its frame k is video frame k).
  EXPECT_NE(expect_failure(args("--truth " + quoted(sample("cmu_01_01_forward_jumps.bvh")) + o), out).find("of --truth is"),
            std::string::npos);
  EXPECT_NE(expect_failure(args("--truth " + quoted(seq_->truth) + o), out).find("has no frame"), std::string::npos);
  // An output folder of other files (an empty one would be taken).
  write("out/keep.txt", "mine\n");
  EXPECT_NE(expect_failure(args("--out " + quoted(out))).find("exists already"), std::string::npos);
  EXPECT_EQ(slurp(out / "keep.txt"), "mine\n");
}

// Every option of the schema is a flag of track (a bool also as --no-KEY), and every one bench
// takes is a --track-KEY of bench.
TEST_F(TrackCli, TakesEveryOptionOfTheSchema) {
  const auto track = run("track --help"), bench = run("bench --help");
  ASSERT_EQ(track.rc, 0) << track.err;
  ASSERT_EQ(bench.rc, 0) << bench.err;
  // A flag of the help: at the start of its line, followed by its type, help or a line break.
  const auto has = [](const std::string& help, const std::string& flag) {
    for (const char after : {' ', '\n'})
      if (help.find("  " + flag + after) != std::string::npos) return true;
    return false;
  };
  const batch::RunOptions defaults;
  batch::visit_run_options(defaults, [&](const OptionField& f, const auto& v) {
    const std::string key(f.key);
    EXPECT_TRUE(has(track.out, "--" + key)) << key << "\n" << track.out;
    if (option_value(v).is_boolean()) EXPECT_TRUE(has(track.out, "--no-" + key)) << key;
    if (f.bench) EXPECT_TRUE(has(bench.out, "--track-" + key)) << key << "\n" << bench.out;
  });
}

// The options tables of docs/tracking.md (flags) and docs/batch.md (manifest keys), as the
// schema makes them: each option, its default and what it takes.
std::string options_table(bool flags) {
  std::string out = "| option | default | what |\n|---|---|---|\n";
  const batch::RunOptions defaults;
  batch::visit_run_options(defaults, [&](const OptionField& f, const auto& v) {
    const nlohmann::json d = option_value(v);
    const std::string shown = d.is_null() ? "none" : d.is_boolean() ? (d.get<bool>() ? "on" : "off")
                              : d.is_string() ? "`" + d.get<std::string>() + "`" : "`" + d.dump() + "`";
    std::string takes;
    if (!f.choices.empty()) takes = fmt::format("; one of {}", fmt::join(f.choices, ", "));
    const std::string name = flags ? (d.is_boolean() ? fmt::format("`--{0}`, `--no-{0}`", f.key) : fmt::format("`--{}`", f.key))
                                   : fmt::format("`{}`", f.key);
    out += fmt::format("| {} | {} | {}{} |\n", name, shown, f.help, takes);
  });
  return out;
}

// HYPOTRACK_OPTIONS_TABLE=1 rewrites the tables in place (after a change to the schema or a default).
TEST(OptionsDoc, ListsEveryOptionAsTheSchemaHasIt) {
  const char* begin = "<!-- options table: generated from the schema by tests/cli/track_cli_test.cpp -->\n";
  const char* end = "<!-- end of the options table -->";
  for (const auto& [file, flags] : {std::pair{"tracking.md", true}, std::pair{"batch.md", false}}) {
    const auto path = std::filesystem::path(HYPOTRACK_DATA_DIR) / ".." / "docs" / file;
    std::string doc = slurp(path);
    const auto a = doc.find(begin), b = doc.find(end);
    ASSERT_TRUE(a != std::string::npos && b != std::string::npos && a < b) << file << " has no options table";
    const std::string table = options_table(flags);
    if (std::getenv("HYPOTRACK_OPTIONS_TABLE")) {
      doc.replace(a + std::strlen(begin), b - a - std::strlen(begin), table);
      std::ofstream(path, std::ios::binary) << doc;
      continue;
    }
    EXPECT_EQ(doc.substr(a + std::strlen(begin), b - a - std::strlen(begin)), table)
        << file << ": regenerate with HYPOTRACK_OPTIONS_TABLE=1 " << "track_cli_test --gtest_filter=OptionsDoc.*";
  }
}

}  // namespace
}  // namespace hypotrack::cli_test
