// `hypotrack batch` as a user runs it, on small synthetic videos: kill-and-resume (SIGKILL) at
// several points, a corrupted checkpoint, a failing sequence, a changed input, a full disk
// (a real tmpfs), shards merged by `batch report`, and a 4-task array on a real local Slurm.
#include <csignal>
#include <fmt/format.h>
#include <map>
#include <sstream>
#include <sys/mount.h>

#include <opencv2/imgcodecs.hpp>

#include "cli/cli_fixture.hpp"
#include "hypotrack/io/frames.hpp"
#include "track/synthetic_sequence.hpp"
#include "hypotrack/io/bvh.hpp"
#include "scoped_env.hpp"

namespace hypotrack::cli_test {
namespace {
namespace fs = std::filesystem;

// Every sequence is a tiny `hypotrack synth` walk: 2 views of 64x48, a flat background,
// 2 empty frames then the person; tracked with PSO (8 particles, 2 generations) at full size on Embree.
constexpr int k_empty = 2;

std::map<std::string, std::string> files_under(const fs::path& dir) {
  std::map<std::string, std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file()) out[fs::relative(e.path(), dir).string()] = slurp(e.path());
  return out;
}

class BatchCliTest : public CliTest {
protected:
  // `sequences` synthetic sequences of 2 views each: 6 tracked frames ("2:"), the last one
  // 5 with a step ("2:12:2" of 10). Generated once per process and copied, since tests alter them.
  fs::path make_manifest(int sequences) {
    static const fs::path cache = fs::temp_directory_path() / fmt::format("hypotrack_batch_synth_{}", ::getpid());
    std::string yaml =
        "defaults: {optimizer: pso, optimizer-options: {particles: 8, generations: 2}, backend: embree, work-size: 64x48,\n"
        "           keypoints: none, empty-frames: 2, seed: 3}\nsequences:\n";
    for (int s = 0; s < sequences; ++s) {
      const bool last = s == sequences - 1;
      // The longer last sequence always starts at frame 707 (the person well in view of both
      // cameras from its first frame); the cache is keyed on everything that makes a sequence.
      const int first = 700 + 7 * (last ? 1 : s);
      const auto source = cache / fmt::format("{}seq_{}_{}", last ? "long_" : "", first, 11 + s);
      if (!fs::exists(source)) {
        run_json(fmt::format("synth --bvh {} --frames {}:{} --cameras 2 --size 64x48 --background '#6a7f5e' --empty-frames {} "
                             "--seed {} --out {} --json",
                             quoted(sample("cmu_131_01_start_walk_stop.bvh")), first, first + (last ? 10 : 6), k_empty, 11 + s,
                             quoted(source)));
      }
      fs::copy(source, dir_ / fmt::format("seq{}", s), fs::copy_options::recursive | fs::copy_options::skip_existing);
      yaml += fmt::format("  - {{name: seq{0}, videos: [seq{0}/cam1.mp4, seq{0}/cam2.mp4], calib: seq{0}/calib.yaml, "
                          "init: \"seq{0}/truth.bvh:{1}\", frames: \"{2}\"}}\n",
                          s, k_empty, last ? "2:12:2" : "2:");
    }
    return write("batch.yaml", yaml);
  }

  // `track` on seq0 of make_manifest(1) as the manifest's defaults run it, with the `videos`
  // given (quoted) and `extra` options, into `out`.
  void track_as_manifest(const std::string& videos, const std::string& extra, const fs::path& out, int empty = k_empty) {
    const auto seq = dir_ / "seq0";
    run_json(fmt::format("track --video {} --calib {} --init-bvh {}:{} --frames 2:12:2 --empty-frames {} --backend embree "
                         "--keypoints none --work-size 64x48 --optimizer pso --optimizer-options '{{\"particles\": 8, \"generations\": 2}}' "
                         "--seed 3 {} --out {} --json",
                         videos, quoted(seq / "calib.yaml"), (seq / "truth.bvh").string(), k_empty, empty, extra, quoted(out)));
  }

  // A run killed at a fault point (batch --fault): a SIGKILL, so no exit status (or the shell's
  // 128 + 9 for it).
  void run_killed(const std::string& fault, const std::string& args) const {
    const auto r = run(args + " --fault " + fault);
    ASSERT_TRUE(r.rc == -1 || r.rc == 128 + SIGKILL) << fault << " did not kill the run (exit " << r.rc << ")\n" << r.err;
  }
  void expect_same_outputs(const fs::path& a, const fs::path& b, int sequences) {
    for (int s = 0; s < sequences; ++s) {
      const auto name = "seq" + std::to_string(s);
      ASSERT_TRUE(fs::exists(b / name)) << b / name;
      EXPECT_EQ(files_under(a / name), files_under(b / name)) << name;
    }
  }
};

TEST_F(BatchCliTest, KilledAnywhereResumesToIdenticalOutputs) {
  const auto manifest = make_manifest(2);
  const auto ref = run_json("batch " + quoted(manifest) + " --out " + quoted(dir_ / "ref") + " --checkpoint-every 2 --checkpoint-seconds 0 --json");
  ASSERT_EQ(ref["sequences"].size(), 2u);
  EXPECT_EQ(ref["sequences"][0]["frames"], 6);
  EXPECT_EQ(ref["sequences"][1]["frames"], 5);   // 2:12:2
  // track's layout, and the error against synth's markers.
  for (const char* file : {"motion.bvh", "frames.jsonl", "summary.json", "overlay_cam1.mp4", "overlay_cam2.mp4"})
    EXPECT_TRUE(fs::exists(dir_ / "ref" / "seq1" / file)) << file;
  const auto jsonl = slurp(dir_ / "ref" / "seq1" / "frames.jsonl");
  EXPECT_EQ(jsonl.find("\"frame\":10,"), jsonl.rfind("\"frame\":")) << jsonl;
  EXPECT_EQ(ref["sequences"][1]["error_mm"].size(), 5u) << ref.dump();
  EXPECT_EQ(read_bvh(dir_ / "ref" / "seq1" / "motion.bvh").motion.frame_count, 5);
  // Between frames (in each sequence), during a checkpoint's write, during seq0's result.json
  // (the 4th checksummed write, after its 3 checkpoints), after the last frame before the summary.
  for (const std::string fault : {"frame:3", "frame:8", "checkpoint-write:2", "checkpoint-write:4", "before-summary:1"}) {
    const auto out = dir_ / ("run_" + fault.substr(0, fault.find(':')) + fault.substr(fault.find(':') + 1));
    const auto args = "batch " + quoted(manifest) + " --out " + quoted(out) + " --checkpoint-every 2 --checkpoint-seconds 0 --json";
    run_killed(fault, args);
    const auto resumed = run_json(args);
    expect_same_outputs(dir_ / "ref", out, 2);
    for (int s = 0; s < 2; ++s) EXPECT_EQ(resumed["sequences"][s]["outputs_digest"], ref["sequences"][s]["outputs_digest"]) << fault;
    if (fault == "frame:3") {
      EXPECT_EQ(resumed["sequences"][0]["resumed_from"], 4);
    }
    if (fault == "before-summary:1") {
      EXPECT_EQ(resumed["sequences"][1]["skipped"], true);
    }
  }
}

TEST_F(BatchCliTest, CorruptedCheckpointResumesFromThePreviousGoodOne) {
  const auto manifest = make_manifest(1);
  const auto args = "batch " + quoted(manifest) + " --out " + quoted(dir_ / "run") + " --checkpoint-every 1 --checkpoint-seconds 0 --json";
  run_json("batch " + quoted(manifest) + " --out " + quoted(dir_ / "ref") + " --checkpoint-every 1 --checkpoint-seconds 0 --json");
  run_killed("frame:4", args);   // checkpoints after frames 2, 4 and 6 (the last two kept); killed after frame 8
  const auto newest = dir_ / "run" / ".batch" / "seq0" / "checkpoint-000003.json";
  ASSERT_TRUE(fs::exists(newest));
  auto text = slurp(newest);
  text[text.size() / 3] ^= 0x20;
  std::ofstream(newest, std::ios::binary) << text;
  const auto resumed = run_json(args);
  EXPECT_EQ(resumed["sequences"][0]["notes"],
            nlohmann::json::array({"checkpoint-000003.json: checksum mismatch", "resumed at frame 6 from checkpoint-000002.json"}));
  expect_same_outputs(dir_ / "ref", dir_ / "run", 1);
}

TEST_F(BatchCliTest, FailuresAreRecordedAndCountedInTheExitStatus) {
  const auto manifest = make_manifest(3);
  const auto good = slurp(dir_ / "seq1" / "cam2.mp4");
  std::ofstream(dir_ / "seq1" / "cam2.mp4", std::ios::binary) << "not a video at all";
  const auto args = "batch " + quoted(manifest) + " --out " + quoted(dir_ / "run") + " --json";
  const auto r = run(args);
  EXPECT_EQ(r.rc, 1) << r.err;
  const auto summary = nlohmann::json::parse(r.out);
  EXPECT_EQ(summary["sequences"][0]["status"], "done");
  EXPECT_EQ(summary["sequences"][1]["status"], "failed");
  EXPECT_NE(summary["sequences"][1]["reason"].get<std::string>().find("cam2.mp4"), std::string::npos) << summary.dump();
  EXPECT_EQ(summary["sequences"][2]["status"], "done");
  EXPECT_NE(r.err.find("batch: 3/3 sequences"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("frames/s, ETA"), std::string::npos) << r.err;
  const auto report = slurp(dir_ / "run" / "report.html");
  EXPECT_NE(report.find("<svg"), std::string::npos);
  EXPECT_NE(report.find("cam2.mp4"), std::string::npos);

  // A changed input restarts only its sequence; finished ones are skipped.
  std::ofstream(dir_ / "seq1" / "cam2.mp4", std::ios::binary) << good;
  const auto again = run_json(args);
  EXPECT_EQ(again["sequences"][0]["skipped"], true);
  EXPECT_EQ(again["sequences"][1]["status"], "done");
  EXPECT_EQ(again["sequences"][1]["skipped"], false);
  // A touched input (same bytes, newer mtime) reruns its sequence, to the same outputs.
  fs::last_write_time(dir_ / "seq2" / "cam1.mp4", fs::last_write_time(dir_ / "seq2" / "cam1.mp4") + std::chrono::hours(1));
  const auto third = run_json(args);
  EXPECT_EQ(third["sequences"][1]["skipped"], true);
  EXPECT_EQ(third["sequences"][2]["skipped"], false);
  EXPECT_EQ(third["sequences"][2]["outputs_digest"], again["sequences"][2]["outputs_digest"]);
}

// The batch's outputs are `track`'s: the same motion, the same frames.jsonl but for each
// line's timings, the same overlays.
TEST_F(BatchCliTest, OutputsAreWhatTrackWrites) {
  const auto manifest = make_manifest(1);
  run_json("batch " + quoted(manifest) + " --out " + quoted(dir_ / "b") + " --checkpoint-every 2 --checkpoint-seconds 0 --json");
  const auto seq = dir_ / "seq0";
  track_as_manifest(quoted(seq / "cam1.mp4") + " " + quoted(seq / "cam2.mp4"), "", dir_ / "t");
  EXPECT_EQ(slurp(dir_ / "b" / "seq0" / "motion.bvh"), slurp(dir_ / "t" / "motion.bvh"));
  std::istringstream batch_lines(slurp(dir_ / "b" / "seq0" / "frames.jsonl")), track_lines(slurp(dir_ / "t" / "frames.jsonl"));
  int lines = 0;
  for (std::string b, t; std::getline(track_lines, t); ++lines) {
    ASSERT_TRUE(std::getline(batch_lines, b));
    auto expected = nlohmann::json::parse(t);
    expected.erase("ms");
    EXPECT_EQ(b, expected.dump()) << lines;
  }
  EXPECT_EQ(lines, 5);
  for (const char* file : {"overlay_cam1.mp4", "overlay_cam2.mp4"})
    EXPECT_EQ(slurp(dir_ / "b" / "seq0" / file), slurp(dir_ / "t" / file)) << file;
}

// `cameras` as `track --cameras`: one view of a 2-camera calibration, by number in the YAML; a
// value that is no list is a manifest error naming the key.
TEST_F(BatchCliTest, CamerasSelectsViewsAsTrackDoes) {
  auto text = slurp(make_manifest(1));
  text.replace(text.find("[seq0/cam1.mp4, seq0/cam2.mp4]"), 30, "[seq0/cam2.mp4]");
  text.replace(text.find("\"2:12:2\""), 8, "\"2:12:2\", options: {cameras: [2]}");
  run_json("batch " + quoted(write("one.yaml", text)) + " --out " + quoted(dir_ / "b") + " --json");
  track_as_manifest(quoted(dir_ / "seq0" / "cam2.mp4"), "--cameras cam2 --no-overlays", dir_ / "t");
  EXPECT_EQ(slurp(dir_ / "b" / "seq0" / "motion.bvh"), slurp(dir_ / "t" / "motion.bvh"));
  EXPECT_EQ(nlohmann::json::parse(slurp(dir_ / "b" / "seq0" / "summary.json"))["cameras"], nlohmann::json::array({"cam2"}));
  text.replace(text.find("cameras: [2]"), 12, "cameras: 2");
  EXPECT_NE(expect_failure("batch " + quoted(write("bad.yaml", text)) + " --out " + quoted(dir_ / "bad"), dir_ / "bad")
                .find("options.cameras: expected a list of camera names or numbers"),
            std::string::npos);
}

// `body` as `track --body`, the file relative to the manifest: the same motion, summary.json
// naming the file; a file that is not there is a manifest error naming the key.
TEST_F(BatchCliTest, BodySetsTheMappingAsTrackDoes) {
  std::string mapping = slurp(fs::path(HYPOTRACK_DATA_DIR) / "body" / "3dsmax.yaml");
  mapping.replace(mapping.find("radius0: [0.15, 0.10]"), 21, "radius0: [0.20, 0.14]");
  const auto body = write("wide.yaml", mapping);
  auto text = slurp(make_manifest(1));
  text.replace(text.find("\"2:12:2\""), 8, "\"2:12:2\", options: {body: wide.yaml}");
  run_json("batch " + quoted(write("wide_manifest.yaml", text)) + " --out " + quoted(dir_ / "b") + " --json");
  const auto seq = dir_ / "seq0";
  track_as_manifest(quoted(seq / "cam1.mp4") + " " + quoted(seq / "cam2.mp4"), "--body " + quoted(body) + " --no-overlays", dir_ / "t");
  EXPECT_EQ(slurp(dir_ / "b" / "seq0" / "motion.bvh"), slurp(dir_ / "t" / "motion.bvh"));
  EXPECT_EQ(nlohmann::json::parse(slurp(dir_ / "b" / "seq0" / "summary.json"))["body"], body.lexically_normal().string());
  text.replace(text.find("body: wide.yaml"), 15, "body: thin.yaml");
  EXPECT_NE(expect_failure("batch " + quoted(write("bad.yaml", text)) + " --out " + quoted(dir_ / "bad"), dir_ / "bad")
                .find("options.body: file not found"),
            std::string::npos);
}

// A manifest and `track` given the same settings run with the same options: every field of the
// options schema agrees in the two summary.json files, and so does the motion.
TEST_F(BatchCliTest, ManifestAndTrackGivenTheSameOptionsAgree) {
  auto text = slurp(make_manifest(1));
  text.replace(text.find("\"2:12:2\""), 8,
               "\"2:12:2\", options: {foreground-threshold: 4.5, foreground-at: input, root-pivot: 0.25, fit-shape-radii-only: true, "
               "lost-view-foreground: 0.05, background-frames: 9, overlays: false, max-error-mm: 5000}");
  run_json("batch " + quoted(write("same.yaml", text)) + " --out " + quoted(dir_ / "b") + " --json");
  const auto seq = dir_ / "seq0";
  track_as_manifest(quoted(seq / "cam1.mp4") + " " + quoted(seq / "cam2.mp4"),
                    "--foreground-threshold 4.5 --foreground-at input --root-pivot 0.25 --fit-shape-radii-only "
                    "--lost-view-foreground 0.05 --background-frames 9 --no-overlays --max-error-mm 5000",
                    dir_ / "t");
  const auto b = nlohmann::json::parse(slurp(dir_ / "b" / "seq0" / "summary.json"));
  const auto t = nlohmann::json::parse(slurp(dir_ / "t" / "summary.json"));
  const batch::RunOptions defaults;
  batch::visit_run_options(defaults, [&](const OptionField& f, const auto&) {
    ASSERT_TRUE(b.contains(f.summary_key()) && t.contains(f.summary_key())) << f.summary_key();
    EXPECT_EQ(b[f.summary_key()], t[f.summary_key()]) << f.summary_key();
  });
  EXPECT_EQ(t["foreground_threshold"], 4.5);
  EXPECT_EQ(t["fit_shape"], true);
  EXPECT_EQ(b["shape_fit"], t["shape_fit"].is_object() ? [&] { auto s = t["shape_fit"]; s.erase("ms"); return s; }() : t["shape_fit"]);
  EXPECT_EQ(slurp(dir_ / "b" / "seq0" / "motion.bvh"), slurp(dir_ / "t" / "motion.bvh"));
}

// `background` as `track --background`: one empty-scene source per video, relative to the manifest
// (here view 1's first empty frame as an image, and view 2's empty frames as FILE:A:B of its own
// video); a file that is not there is a manifest error.
TEST_F(BatchCliTest, BackgroundTakesTheEmptySceneAsTrackDoes) {
  auto text = slurp(make_manifest(1));
  const auto seq = dir_ / "seq0";
  VideoReader reader(seq / "cam1.mp4");
  cv::Mat frame;
  ASSERT_TRUE(reader.read(frame));
  ASSERT_TRUE(cv::imwrite((dir_ / "scene1.png").string(), frame));
  text.replace(text.find("\"2:12:2\""), 8,
               fmt::format("\"2:12:2\", options: {{empty-frames: 0, background: [scene1.png, \"seq0/cam2.mp4:0:{}\"]}}", k_empty));
  run_json("batch " + quoted(write("scene.yaml", text)) + " --out " + quoted(dir_ / "b") + " --json");
  track_as_manifest(quoted(seq / "cam1.mp4") + " " + quoted(seq / "cam2.mp4"),
                    fmt::format("--background {} {}:0:{} --no-overlays", quoted(dir_ / "scene1.png"), (seq / "cam2.mp4").string(), k_empty),
                    dir_ / "t", 0);
  EXPECT_EQ(slurp(dir_ / "b" / "seq0" / "motion.bvh"), slurp(dir_ / "t" / "motion.bvh"));
  const auto summary = nlohmann::json::parse(slurp(dir_ / "b" / "seq0" / "summary.json"));
  EXPECT_EQ(summary["background"][1], fmt::format("{}:0:{}", (seq / "cam2.mp4").lexically_normal().string(), k_empty));
  text.replace(text.find("scene1.png"), 10, "scene3.png");
  EXPECT_NE(expect_failure("batch " + quoted(write("bad.yaml", text)) + " --out " + quoted(dir_ / "bad"), dir_ / "bad")
                .find("options.background: file not found"),
            std::string::npos);
}

// As `track` does: with the sequence's empty frames, no median warning; without them the median
// start holds the small, slow walker entirely, and the sequence fails with that reason; a walker
// who moves more is tracked with the warning.
TEST_F(BatchCliTest, AMedianStartThatHoldsThePersonSaysSo) {
  const auto manifest = make_manifest(1);
  const auto with_empty = run("batch " + quoted(manifest) + " --out " + quoted(dir_ / "a") + " --json");
  ASSERT_EQ(with_empty.rc, 0) << with_empty.err;
  EXPECT_EQ(with_empty.err.find("temporal median"), std::string::npos) << with_empty.err;
  auto text = slurp(manifest);
  text.replace(text.find("empty-frames: 2"), 15, "empty-frames: 0");
  const auto median = run("batch " + quoted(write("median.yaml", text)) + " --out " + quoted(dir_ / "b") + " --json");
  EXPECT_NE(median.rc, 0);
  EXPECT_NE(median.err.find("seq0 FAILED"), std::string::npos) << median.err;
  EXPECT_NE(median.err.find("the background started from the clip's temporal median"), std::string::npos) << median.err;

  // A walker in every frame but moving (track's case in TrackCli.WarnsWhenTheMedianBackgroundHoldsThePerson):
  // the sequence is tracked, with one warning naming it.
  const auto held = track_test::make_synthetic_sequence(dir_ / "held", 2, 5, 160, 120, 700, 4, 0);
  const auto manifest_held = write(
      "held.yaml", fmt::format("defaults: {{optimizer: c2f, optimizer-options: {{samples_per_dof: 2, beam: 1, gradient_iterations: 1}},\n"
                               "           backend: embree, keypoints: none, work-size: 80x60, overlays: false}}\n"
                               "sequences:\n  - {{name: held, videos: ['{}', '{}'], calib: '{}', init: '{}:0', frames: '0:5'}}\n",
                               held.videos[0].string(), held.videos[1].string(), held.calib.string(), held.truth.string()));
  const auto warned = run("batch " + quoted(manifest_held) + " --out " + quoted(dir_ / "c") + " --json");
  ASSERT_EQ(warned.rc, 0) << warned.err;
  const std::string warning = "hypotrack: warning: held: at the first pose little of the model is foreground";
  EXPECT_NE(warned.err.find(warning), std::string::npos) << warned.err;
  EXPECT_EQ(warned.err.find(warning), warned.err.rfind(warning)) << "one warning: " << warned.err;
}

TEST_F(BatchCliTest, ALostTrackFailsTheSequence) {
  auto text = slurp(make_manifest(1));
  text.replace(text.find("\"2:12:2\""), 8, "\"2:12:2\", options: {max-error-mm: 0.5}");
  const auto r = run("batch " + quoted(write("lost.yaml", text)) + " --out " + quoted(dir_ / "run") + " --json");
  EXPECT_EQ(r.rc, 1) << r.err;
  const auto reason = nlohmann::json::parse(r.out)["sequences"][0]["reason"].get<std::string>();
  EXPECT_EQ(reason.rfind("lost track: frame ", 0), 0u) << reason;
  EXPECT_FALSE(fs::exists(dir_ / "run" / "seq0"));
}

// on-bad-frame in a manifest, as `track --on-bad-frame`: walk_0 (data/batch) with its video
// frame 5 zeroed in the file (its sample in the MP4, as errors_test does), which FFmpeg cannot
// decode. `predict` (from the defaults) tracks through it to what track writes, also when killed
// after that frame and resumed; `stop` (the sequence's own option) fails that sequence with the
// video and frame; a value that is neither is a manifest error naming the key.
TEST_F(BatchCliTest, OnBadFramePredictsOrStopsAsTrackDoes) {
  const auto data = fs::path(HYPOTRACK_DATA_DIR) / "batch" / "walk_0";
  fs::copy(data, dir_ / "bad");
  std::string video = slurp(data / "cam1.mp4");
  std::fill_n(video.begin() + 723, 123, '\0');
  std::ofstream(dir_ / "bad" / "cam1.mp4", std::ios::binary | std::ios::trunc) << video;
  const std::string sequence =
      "{{name: {}, videos: [bad/cam1.mp4, bad/cam2.mp4], calib: bad/calib.yaml, init: \"bad/truth.bvh:2\", frames: \"2:\"{}}}";
  const auto manifest = write("bad.yaml", "defaults: {optimizer: pso, optimizer-options: {particles: 8, generations: 2}, backend: embree,\n"
                                          "           keypoints: none, work-size: 80x60, empty-frames: 2, seed: 3, on-bad-frame: predict}\nsequences:\n  - " +
                                              fmt::format(fmt::runtime(sequence), "predicted", "") + "\n  - " +
                                              fmt::format(fmt::runtime(sequence), "stopped", ", options: {on-bad-frame: stop}") + "\n");
  const std::string every = " --checkpoint-every 1 --checkpoint-seconds 0 --json";
  const auto r = run("batch " + quoted(manifest) + " --out " + quoted(dir_ / "ref") + every);
  EXPECT_EQ(r.rc, 1) << r.err;
  const auto ref = nlohmann::json::parse(r.out);
  const auto bad = (dir_ / "bad" / "cam1.mp4").string();
  EXPECT_EQ(ref["sequences"][0]["status"], "done") << ref.dump();
  EXPECT_EQ(ref["sequences"][0]["frames"], 8);
  EXPECT_EQ(ref["sequences"][1]["reason"], bad + ": frame 5: cannot decode (a corrupt frame; later frames decode)");
  EXPECT_NE(r.err.find("warning: predicted: " + bad + ": frame 5: cannot decode"), std::string::npos) << r.err;
  const auto summary = nlohmann::json::parse(slurp(dir_ / "ref" / "predicted" / "summary.json"));
  EXPECT_EQ(summary["corrupt_frames"], nlohmann::json::parse(R"([{"frame": 5, "video": ")" + bad + R"("}])"));

  run_json(fmt::format("track --video {} {} --calib {} --init-bvh {}:2 --frames 2: --empty-frames 2 --backend embree --work-size 80x60 "
                       "--keypoints none --optimizer pso --optimizer-options '{{\"particles\": 8, \"generations\": 2}}' --seed 3 --on-bad-frame predict "
                       "--out {} --json",
                       quoted(bad), quoted(dir_ / "bad" / "cam2.mp4"), quoted(dir_ / "bad" / "calib.yaml"),
                       (dir_ / "bad" / "truth.bvh").string(), quoted(dir_ / "t")));
  for (const char* file : {"motion.bvh", "overlay_cam1.mp4", "overlay_cam2.mp4"})
    EXPECT_EQ(slurp(dir_ / "ref" / "predicted" / file), slurp(dir_ / "t" / file)) << file;
  EXPECT_EQ(nlohmann::json::parse(slurp(dir_ / "t" / "summary.json"))["corrupt_frames"], summary["corrupt_frames"]);

  const auto args = "batch " + quoted(manifest) + " --out " + quoted(dir_ / "run") + every;
  run_killed("frame:6", args);   // after the predicted frame 5 (the 4th) and two more
  const auto resumed = nlohmann::json::parse(run(args).out);
  EXPECT_EQ(resumed["sequences"][0]["resumed_from"], 7);
  EXPECT_EQ(files_under(dir_ / "run" / "predicted"), files_under(dir_ / "ref" / "predicted"));

  auto text = slurp(manifest);
  text.replace(text.find("on-bad-frame: stop"), 18, "on-bad-frame: skip");
  EXPECT_EQ(expect_failure("batch " + quoted(write("skip.yaml", text)) + " --out " + quoted(dir_ / "skip"), dir_ / "skip"),
            "hypotrack: error: " + (dir_ / "skip.yaml").string() +
                ": sequences[1] (stopped).options.on-bad-frame: 'skip' is not one of stop, predict\n");
}

TEST_F(BatchCliTest, TheExampleManifestRuns) {
  const auto example = std::string(HYPOTRACK_DATA_DIR) + "/batch/example.yaml";
  const auto summary = run_json("batch '" + example + "' --out " + quoted(dir_ / "out") + " --json");
  ASSERT_EQ(summary["sequences"].size(), 2u);
  for (const auto& r : summary["sequences"]) EXPECT_EQ(r["status"], "done") << r.dump();
  EXPECT_EQ(summary["sequences"][1]["frames"], 4);
  for (const char* file : {"motion.bvh", "frames.jsonl", "summary.json", "overlay_cam1.mp4", "overlay_cam2.mp4"})
    EXPECT_TRUE(fs::exists(dir_ / "out" / "walk_1_c2f" / file)) << file;
  EXPECT_EQ(summary["sequences"][0]["error_mm"].size(), 8u);   // markers.jsonl beside the videos
  EXPECT_EQ(summary["sequences"][1]["error_mm"].size(), 4u);   // truth: walk_1/truth.bvh
  EXPECT_NE(summary["sequences"][1]["error"]["truth"].get<std::string>().find("truth.bvh"), std::string::npos);
}

// Ground truth named by `truth` (a synth folder, or a BVH) gives each sequence the MPJPE that
// `hypotrack eval` computes from its outputs, the merged summary a frame-weighted mean and the
// report an error column and plot; a sequence without any ground truth has no error.
TEST_F(BatchCliTest, TruthKeyGivesErrorsInTheSummaryAndTheReport) {
  const auto text = slurp(make_manifest(1));
  fs::create_directories(dir_ / "bare");   // the videos without synth's markers.jsonl beside them
  for (const char* f : {"cam1.mp4", "cam2.mp4", "calib.yaml", "truth.bvh"}) fs::copy(dir_ / "seq0" / f, dir_ / "bare" / f);
  const std::string inputs = "videos: [bare/cam1.mp4, bare/cam2.mp4], calib: bare/calib.yaml, init: \"bare/truth.bvh:2\", frames: \"2:\"";
  const auto manifest = write("truth.yaml", text.substr(0, text.find("sequences:")) + "sequences:\n" +
                                                "  - {name: folder, " + inputs + ", truth: seq0/}\n" +
                                                "  - {name: bvh, " + inputs + ", truth: bare/truth.bvh}\n" +
                                                "  - {name: none, " + inputs + "}\n");
  const auto summary = run_json("batch " + quoted(manifest) + " --out " + quoted(dir_ / "out") + " --json");
  const auto& seqs = summary["sequences"];
  ASSERT_TRUE(seqs[0].contains("error") && seqs[1].contains("error")) << summary.dump();
  const auto eval = run_json("eval --truth " + quoted(dir_ / "seq0") + " --estimate " + quoted(dir_ / "out" / "folder") +
                             " --plot " + quoted(dir_ / "eval.png") + " --json");
  EXPECT_EQ(seqs[0]["error"]["truth"], (dir_ / "seq0" / "markers.jsonl").string());
  EXPECT_NEAR(seqs[0]["error"]["mpjpe_mm"].get<double>(), eval["mpjpe_mm"].get<double>(), 1e-9);
  EXPECT_NEAR(seqs[0]["error"]["pa_mpjpe_mm"].get<double>(), eval["pa_mpjpe_mm"].get<double>(), 1e-9);
  EXPECT_EQ(seqs[0]["error_mm"], eval["per_frame_mm"]);
  // The same tracking against the BVH synth rendered: its markers are markers.jsonl's (6 decimals).
  EXPECT_EQ(seqs[1]["error"]["truth"], (dir_ / "bare" / "truth.bvh").string());
  EXPECT_EQ(slurp(dir_ / "out" / "bvh" / "frames.jsonl"), slurp(dir_ / "out" / "folder" / "frames.jsonl"));
  ASSERT_EQ(seqs[1]["error_mm"].size(), 10u);
  for (std::size_t k = 0; k < 10; ++k)
    EXPECT_NEAR(seqs[1]["error_mm"][k].get<double>(), seqs[0]["error_mm"][k].get<double>(), 0.01) << k;
  EXPECT_FALSE(seqs[2].contains("error"));
  EXPECT_FALSE(seqs[2].contains("error_mm"));
  const auto merged = nlohmann::json::parse(slurp(dir_ / "out" / "summary.json"));
  EXPECT_EQ(merged["error"]["sequences"], 2);
  EXPECT_EQ(merged["error"]["frames"], 20);
  EXPECT_NEAR(merged["error"]["mpjpe_mm"].get<double>(),
              (seqs[0]["error"]["mpjpe_mm"].get<double>() + seqs[1]["error"]["mpjpe_mm"].get<double>()) / 2, 1e-9);
  const auto report = slurp(dir_ / "out" / "report.html");
  EXPECT_NE(report.find("Against ground truth (2 sequences, 20 frames): MPJPE"), std::string::npos);
  EXPECT_NE(report.find("error (mm)"), std::string::npos);
  EXPECT_NE(report.find("<th>MPJPE mm</th>"), std::string::npos);
}

TEST_F(BatchCliTest, ManifestErrorsStopBeforeAnythingIsWritten) {
  const auto manifest = make_manifest(2);
  auto text = slurp(manifest);
  text.replace(text.find("seq1/cam1.mp4"), 13, "missing.mp4");
  const auto bad = write("bad.yaml", text);
  const auto reason = expect_failure("batch " + quoted(bad) + " --out " + quoted(dir_ / "out"), dir_ / "out");
  EXPECT_EQ(reason, "hypotrack: error: " + bad.string() + ": sequences[1] (seq1).videos[0]: file not found: " +
                        (dir_ / "missing.mp4").string() + "\n");
  expect_failure("batch " + quoted(manifest) + " --out " + quoted(dir_ / "out") + " --shard 2/2", dir_ / "out");
}

// A real full disk (a tmpfs): seq0 is done first (shard 0/2), then a file fills the disk to
// leave room for about 1.5 of seq1's checkpoints. seq1 fails at its second with the reason,
// seq0 is intact, and once there is room again seq1 resumes from its first checkpoint (nothing
// already written was lost) to the same outputs as a run that never hit the wall.
TEST_F(BatchCliTest, FullDiskFailsThatSequenceAndLosesNothing) {
  if (::geteuid() != 0) GTEST_SKIP() << "mounting a small tmpfs needs root";
  const auto manifest = make_manifest(2);
  const auto ref = run_json("batch " + quoted(manifest) + " --out " + quoted(dir_ / "ref") + " --checkpoint-every 2 --checkpoint-seconds 0 --json");
  const auto checkpoint = ref["sequences"][1]["timing"]["checkpoint_bytes_max"].get<std::uintmax_t>();
  const auto disk = dir_ / "disk";
  fs::create_directories(disk);
  if (::mount("tmpfs", disk.c_str(), "tmpfs", 0, "size=16m") != 0) GTEST_SKIP() << "cannot mount a tmpfs here";
  const auto args = "batch " + quoted(manifest) + " --out " + quoted(disk / "out") + " --checkpoint-every 2 --checkpoint-seconds 0 --json";
  const auto first = run(args + " --shard 0/2");
  {
    std::ofstream filler(disk / "filler", std::ios::binary);
    const std::string block(4096, 'x');
    while (fs::space(disk).available > checkpoint * 3 / 2 && filler.write(block.data(), block.size())) filler.flush();
  }
  const auto full = run(args);
  const auto seq0 = files_under(disk / "out" / "seq0");
  const bool seq1_appeared = fs::exists(disk / "out" / "seq1");
  fs::remove(disk / "filler");
  const auto again = run(args);
  const auto seq1 = files_under(disk / "out" / "seq1");
  ::umount(disk.c_str());
  ASSERT_EQ(first.rc, 0) << first.err;
  EXPECT_NE(full.rc, 0);
  EXPECT_NE(full.err.find("seq1 FAILED: "), std::string::npos) << full.err;
  EXPECT_NE(full.err.find("No space left on device"), std::string::npos) << full.err;
  EXPECT_EQ(seq0, files_under(dir_ / "ref" / "seq0"));
  EXPECT_FALSE(seq1_appeared);
  ASSERT_EQ(again.rc, 0) << again.err;
  const auto summary = nlohmann::json::parse(again.out);
  EXPECT_EQ(summary["sequences"][0]["skipped"], true);
  EXPECT_EQ(summary["sequences"][1]["resumed_from"], 6) << summary.dump();
  EXPECT_EQ(seq1, files_under(dir_ / "ref" / "seq1"));
}

TEST_F(BatchCliTest, ShardsMergeIntoTheSingleProcessSummary) {
  const auto manifest = make_manifest(3);
  const auto whole = run_json("batch " + quoted(manifest) + " --out " + quoted(dir_ / "whole") + " --json");
  for (int i = 0; i < 2; ++i) run_json("batch " + quoted(manifest) + " --out " + quoted(dir_ / "shards") + " --shard " + std::to_string(i) + "/2 --json");
  const auto merged = run_json("batch report " + quoted(dir_ / "shards") + " --json");
  EXPECT_EQ(merged["missing_shards"], nlohmann::json::array());
  ASSERT_EQ(merged["sequences"].size(), 3u);
  for (int s = 0; s < 3; ++s)
    for (const char* key : {"name", "status", "frames", "outputs_digest", "fingerprint"})
      EXPECT_EQ(merged["sequences"][s][key], whole["sequences"][s][key]) << s << key;
  EXPECT_TRUE(fs::exists(dir_ / "shards" / "report.html"));
  expect_same_outputs(dir_ / "whole", dir_ / "shards", 3);
}

TEST_F(BatchCliTest, SlurmScriptFollowsTheOptions) {
  const auto manifest = make_manifest(3);
  const auto j = run_json("batch slurm " + quoted(manifest) + " --out " + quoted(dir_ / "b") +
                          " --tasks 2 --cpus 3 --partition gpu --time 01:30:00 --checkpoint-every 10 --checkpoint-seconds 2.5 --json");
  EXPECT_EQ(j["tasks"], 2);
  EXPECT_EQ(j["submitted"], false);
  const auto script = slurp(dir_ / "b" / "slurm" / "batch.sbatch");
  for (const std::string line : {"#SBATCH --array=0-1\n", "#SBATCH --cpus-per-task=3\n", "#SBATCH --partition=gpu\n",
                                 "#SBATCH --time=01:30:00\n", "#SBATCH --requeue\n", "export LP_NUM_THREADS=\"${SLURM_CPUS_PER_TASK:-3}\"\n"})
    EXPECT_NE(script.find(line), std::string::npos) << line << script;
  EXPECT_NE(script.find(" batch '" + manifest.string() + "' --out '" + (dir_ / "b").string() + "' --checkpoint-every 10 --checkpoint-seconds 2.5\n"),
            std::string::npos) << script;
  expect_failure("batch slurm " + quoted(dir_ / "nope.yaml") + " --out " + quoted(dir_ / "c"), dir_ / "c");
}

// The issue's end-to-end test: a real single-node Slurm from Debian's packages
// (scripts/slurm-local.sh), a 4-task array, the merged report against a local run.
TEST_F(BatchCliTest, FourTaskArrayOnARealLocalSlurm) {
  if (std::system("command -v slurmctld >/dev/null && command -v slurmd >/dev/null && command -v sbatch >/dev/null && command -v munged >/dev/null") != 0)
    GTEST_SKIP() << "Slurm is not installed (Debian: slurmctld slurmd slurm-client munge; scripts/setup.sh installs them)";
  if (::geteuid() != 0) GTEST_SKIP() << "the local Slurm runs its daemons as root";
  const auto cluster = dir_ / "slurm";
  const std::string env = "HYPOTRACK_SLURM_DIR=" + quoted(cluster) + " HYPOTRACK_SLURM_PORT=" + std::to_string(17000 + 2 * (::getpid() % 400));
  const std::string script = std::string(HYPOTRACK_DATA_DIR) + "/../scripts/slurm-local.sh";
  if (std::system((env + " bash '" + script + "' start >&2").c_str()) != 0) {
    std::system((env + " bash '" + script + "' stop").c_str());
    FAIL() << "the local Slurm did not start; logs in " << cluster;
  }
  const std::string slurm_conf = (cluster / "slurm.conf").string();
  const test::ScopedEnv slurm_env("SLURM_CONF", slurm_conf.c_str());
  const auto manifest = make_manifest(4);
  const auto local = run_json("batch " + quoted(manifest) + " --out " + quoted(dir_ / "local") + " --json");
  const auto submitted = run("batch slurm " + quoted(manifest) + " --out " + quoted(dir_ / "array") + " --cpus 1 --time 00:05:00 --submit --wait --json");
  std::system((env + " bash '" + script + "' stop").c_str());
  ASSERT_EQ(submitted.rc, 0) << submitted.err << submitted.out;
  const auto job = nlohmann::json::parse(submitted.out);
  EXPECT_EQ(job["tasks"], 4);
  EXPECT_EQ(job["sbatch_exit"], 0) << slurp(dir_ / "array" / "slurm" / "batch.sbatch");
  for (int i = 0; i < 4; ++i) EXPECT_TRUE(fs::exists(dir_ / "array" / ("summary-" + std::to_string(i) + "-of-4.json"))) << i;
  const auto merged = run_json("batch report " + quoted(dir_ / "array") + " --json");
  EXPECT_EQ(merged["shards"], 4);
  ASSERT_EQ(merged["sequences"].size(), 4u);
  for (int s = 0; s < 4; ++s)
    for (const char* key : {"name", "status", "frames", "outputs_digest", "fingerprint"})
      EXPECT_EQ(merged["sequences"][s][key], local["sequences"][s][key]) << s << key;
  expect_same_outputs(dir_ / "local", dir_ / "array", 4);
}

}  // namespace
}  // namespace hypotrack::cli_test
