// `hypotrack batch` as a user runs it, on small synthetic videos: kill-and-resume (SIGKILL) at
// several points, a corrupted checkpoint, a failing sequence, a changed input, a full disk
// (a real tmpfs), shards merged by `batch report`, and a 4-task array on a real local Slurm.
#include <csignal>
#include <fmt/format.h>
#include <map>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <sys/mount.h>

#include "cli/cli_fixture.hpp"
#include "hypotrack/io/calibration.hpp"

namespace hypotrack::cli_test {
namespace {
namespace fs = std::filesystem;

constexpr int k_width = 64, k_height = 48;

// A moving, colour-changing pattern: every frame differs, so a frame skipped or repeated on
// resume changes the outputs.
void write_video(const fs::path& path, int frames, int seed) {
  cv::VideoWriter writer(path.string(), cv::CAP_OPENCV_MJPEG, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 25.0,
                         cv::Size(k_width, k_height));
  ASSERT_TRUE(writer.isOpened()) << path;
  for (int f = 0; f < frames; ++f) {
    cv::Mat frame(k_height, k_width, CV_8UC3, cv::Scalar(40 + 3 * seed, 90, 160 - 2 * f));
    cv::circle(frame, {8 + f % 48, 12 + seed * 5 % 24}, 9, cv::Scalar((f * 37 + seed * 11) % 256, 200 - f, 30 + f), -1);
    writer.write(frame);
  }
}

std::map<std::string, std::string> files_under(const fs::path& dir) {
  std::map<std::string, std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file()) out[fs::relative(e.path(), dir).string()] = slurp(e.path());
  return out;
}

class BatchCliTest : public CliTest {
protected:
  // `sequences` synthetic sequences of 2 views each; 30 frames, the last one 40 with a step.
  fs::path make_manifest(int sequences) {
    std::vector<Camera> cameras(2);
    for (int c = 0; c < 2; ++c) {
      cameras[c].name = "cam" + std::to_string(c + 1);
      cameras[c].width = k_width;
      cameras[c].height = k_height;
      cameras[c].fx = cameras[c].fy = 60;
      cameras[c].cx = k_width / 2.0;
      cameras[c].cy = k_height / 2.0;
      cameras[c].distortion = {-0.1, 0.01, 0, 0, 0};
      cameras[c].t = {0, 0, 4};
    }
    write_calibration(dir_ / "calib.yaml", cameras);
    fs::copy_file(sample("cmu_02_01_walk_iclone.bvh"), dir_ / "walk.bvh");
    std::string yaml = "defaults: {iterations: 3}\nsequences:\n";
    for (int s = 0; s < sequences; ++s) {
      const bool last = s == sequences - 1;
      for (int v = 0; v < 2; ++v) write_video(dir_ / fmt::format("seq{}_cam{}.avi", s, v), last ? 40 : 30, 2 * s + v);
      yaml += fmt::format("  - {{name: seq{0}, videos: [seq{0}_cam0.avi, seq{0}_cam1.avi], calib: calib.yaml, init: \"walk.bvh:{0}\"{1}}}\n", s,
                  last ? ", frames: \"2:38:3\"" : "");
    }
    return write("batch.yaml", yaml);
  }

  // A run killed by HYPOTRACK_FAULT (inherited through popen): a SIGKILL, so no exit status
  // (or the shell's 128 + 9 for it).
  void run_killed(const std::string& fault, const std::string& args) const {
    ::setenv("HYPOTRACK_FAULT", fault.c_str(), 1);
    const auto r = run(args);
    ::unsetenv("HYPOTRACK_FAULT");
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
  const auto ref = run_json("batch " + quoted(manifest) + " --out " + quoted(dir_ / "ref") + " --checkpoint-every 5 --json");
  ASSERT_EQ(ref["sequences"].size(), 2u);
  EXPECT_EQ(ref["sequences"][0]["frames"], 30);
  EXPECT_EQ(ref["sequences"][1]["frames"], 12);   // 2:38:3
  EXPECT_EQ(slurp(dir_ / "ref" / "seq0" / "observations.jsonl").find("\"frame\":29"), slurp(dir_ / "ref" / "seq0" / "observations.jsonl").rfind("\"frame\":"));
    // Between frames (in each sequence), during a checkpoint's write, during the 7th checksummed
  // write (seq0's result.json, after its 6 checkpoints), after the last frame before the summary.
  for (const std::string fault : {"frame:7", "frame:31", "checkpoint-write:2", "checkpoint-write:7", "before-summary:1"}) {
    const auto out = dir_ / ("run_" + fault.substr(0, fault.find(':')) + fault.substr(fault.find(':') + 1));
    const auto args = "batch " + quoted(manifest) + " --out " + quoted(out) + " --checkpoint-every 5 --json";
    run_killed(fault, args);
    const auto resumed = run_json(args);
    expect_same_outputs(dir_ / "ref", out, 2);
    for (int s = 0; s < 2; ++s) EXPECT_EQ(resumed["sequences"][s]["outputs_sha256"], ref["sequences"][s]["outputs_sha256"]) << fault;
    if (fault == "frame:7") {
      EXPECT_EQ(resumed["sequences"][0]["resumed_from"], 5);
    }
    if (fault == "before-summary:1") {
      EXPECT_EQ(resumed["sequences"][1]["skipped"], true);
    }
  }
}

TEST_F(BatchCliTest, CorruptedCheckpointResumesFromThePreviousGoodOne) {
  const auto manifest = make_manifest(1);
  const auto args = "batch " + quoted(manifest) + " --out " + quoted(dir_ / "run") + " --checkpoint-every 2 --json";
  run_json("batch " + quoted(manifest) + " --out " + quoted(dir_ / "ref") + " --checkpoint-every 2 --json");
  run_killed("frame:9", args);   // checkpoints after 2, 4, 6 and 8 frames (the last two kept); 2:38:3 puts 8 at frame 26
  const auto newest = dir_ / "run" / ".batch" / "seq0" / "checkpoint-000004.json";
  ASSERT_TRUE(fs::exists(newest));
  auto text = slurp(newest);
  text[text.size() / 3] ^= 0x20;
  std::ofstream(newest, std::ios::binary) << text;
  const auto resumed = run_json(args);
  EXPECT_EQ(resumed["sequences"][0]["notes"],
            nlohmann::json::array({"checkpoint-000004.json: checksum mismatch", "resumed at frame 20 from checkpoint-000003.json"}));
  expect_same_outputs(dir_ / "ref", dir_ / "run", 1);
}

TEST_F(BatchCliTest, FailuresAreRecordedAndCountedInTheExitStatus) {
  const auto manifest = make_manifest(3);
  std::ofstream(dir_ / "seq1_cam1.avi", std::ios::binary) << "not a video at all";
  const auto args = "batch " + quoted(manifest) + " --out " + quoted(dir_ / "run") + " --json";
  const auto r = run(args);
  EXPECT_EQ(r.rc, 1) << r.err;
  const auto summary = nlohmann::json::parse(r.out);
  EXPECT_EQ(summary["sequences"][0]["status"], "done");
  EXPECT_EQ(summary["sequences"][1]["status"], "failed");
  EXPECT_NE(summary["sequences"][1]["reason"].get<std::string>().find("seq1_cam1.avi"), std::string::npos) << summary.dump();
  EXPECT_EQ(summary["sequences"][2]["status"], "done");
  EXPECT_NE(r.err.find("batch: 3/3 sequences"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("frames/s, ETA"), std::string::npos) << r.err;
  const auto report = slurp(dir_ / "run" / "report.html");
  EXPECT_NE(report.find("<svg"), std::string::npos);
  EXPECT_NE(report.find("seq1_cam1.avi"), std::string::npos);

  // A changed input restarts only its sequence; finished ones are skipped.
  write_video(dir_ / "seq1_cam1.avi", 30, 99);
  const auto again = run_json(args);
  EXPECT_EQ(again["sequences"][0]["skipped"], true);
  EXPECT_EQ(again["sequences"][1]["status"], "done");
  EXPECT_EQ(again["sequences"][1]["skipped"], false);
  write_video(dir_ / "seq2_cam0.avi", 40, 77);
  const auto third = run_json(args);
  EXPECT_EQ(third["sequences"][1]["skipped"], true);
  EXPECT_EQ(third["sequences"][2]["skipped"], false);
  EXPECT_NE(third["sequences"][2]["outputs_sha256"], again["sequences"][2]["outputs_sha256"]);
}

TEST_F(BatchCliTest, TheExampleManifestRuns) {
  const auto example = std::string(HYPOTRACK_DATA_DIR) + "/batch/example.yaml";
  const auto summary = run_json("batch '" + example + "' --out " + quoted(dir_ / "out") + " --json");
  ASSERT_EQ(summary["sequences"].size(), 2u);
  for (const auto& r : summary["sequences"]) EXPECT_EQ(r["status"], "done") << r.dump();
  EXPECT_TRUE(fs::exists(dir_ / "out" / "pose2sim_cam01_apf" / "observations.jsonl"));
}

TEST_F(BatchCliTest, ManifestErrorsStopBeforeAnythingIsWritten) {
  const auto manifest = make_manifest(2);
  auto text = slurp(manifest);
  text.replace(text.find("seq1_cam0.avi"), 13, "missing.avi");
  const auto bad = write("bad.yaml", text);
  const auto reason = expect_failure("batch " + quoted(bad) + " --out " + quoted(dir_ / "out"), dir_ / "out");
  EXPECT_EQ(reason, "hypotrack: error: " + bad.string() + ": sequences[1] (seq1).videos[0]: file not found: " +
                        (dir_ / "missing.avi").string() + "\n");
  expect_failure("batch " + quoted(manifest) + " --out " + quoted(dir_ / "out") + " --shard 2/2", dir_ / "out");
}

// A real full disk (a 40 KiB tmpfs): seq0 fits, seq1 does not. seq1 fails with the reason,
// seq0 is intact, and once there is room again seq1 resumes from its checkpoint (nothing
// already written was lost) to the same outputs as a run that never hit the wall.
TEST_F(BatchCliTest, FullDiskFailsThatSequenceAndLosesNothing) {
  if (::geteuid() != 0) GTEST_SKIP() << "mounting a small tmpfs needs root";
  const auto manifest = make_manifest(2);
  run_json("batch " + quoted(manifest) + " --out " + quoted(dir_ / "ref") + " --checkpoint-every 5 --json");
  const auto disk = dir_ / "disk";
  fs::create_directories(disk);
  if (::mount("tmpfs", disk.c_str(), "tmpfs", 0, "size=40k") != 0) GTEST_SKIP() << "cannot mount a tmpfs here";
  const auto args = "batch " + quoted(manifest) + " --out " + quoted(disk / "out") + " --checkpoint-every 5 --json";
  const auto full = run(args);
  const auto seq0 = files_under(disk / "out" / "seq0");
  const bool seq1_appeared = fs::exists(disk / "out" / "seq1");
  const bool grown = ::mount("tmpfs", disk.c_str(), "tmpfs", MS_REMOUNT, "size=4m") == 0;
  const auto again = grown ? run(args) : CliResult{};
  const auto seq1 = grown ? files_under(disk / "out" / "seq1") : std::map<std::string, std::string>{};
  ::umount(disk.c_str());
  EXPECT_NE(full.rc, 0);
  EXPECT_NE(full.err.find("seq1 FAILED: "), std::string::npos) << full.err;
  EXPECT_NE(full.err.find("write failed"), std::string::npos) << full.err;
  EXPECT_EQ(seq0, files_under(dir_ / "ref" / "seq0"));
  EXPECT_FALSE(seq1_appeared);
  ASSERT_TRUE(grown);
  ASSERT_EQ(again.rc, 0) << again.err;
  const auto summary = nlohmann::json::parse(again.out);
  EXPECT_EQ(summary["sequences"][0]["skipped"], true);
  EXPECT_FALSE(summary["sequences"][1]["resumed_from"].is_null()) << summary.dump();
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
    for (const char* key : {"name", "status", "frames", "outputs_sha256", "fingerprint"})
      EXPECT_EQ(merged["sequences"][s][key], whole["sequences"][s][key]) << s << key;
  EXPECT_TRUE(fs::exists(dir_ / "shards" / "report.html"));
  expect_same_outputs(dir_ / "whole", dir_ / "shards", 3);
}

TEST_F(BatchCliTest, SlurmScriptFollowsTheOptions) {
  const auto manifest = make_manifest(3);
  const auto j = run_json("batch slurm " + quoted(manifest) + " --out " + quoted(dir_ / "b") +
                          " --tasks 2 --cpus 3 --partition gpu --time 01:30:00 --checkpoint-every 10 --json");
  EXPECT_EQ(j["tasks"], 2);
  EXPECT_EQ(j["submitted"], false);
  const auto script = slurp(dir_ / "b" / "slurm" / "batch.sbatch");
  for (const std::string line : {"#SBATCH --array=0-1\n", "#SBATCH --cpus-per-task=3\n", "#SBATCH --partition=gpu\n",
                                 "#SBATCH --time=01:30:00\n", "#SBATCH --requeue\n", "export LP_NUM_THREADS=\"${SLURM_CPUS_PER_TASK:-3}\"\n"})
    EXPECT_NE(script.find(line), std::string::npos) << line << script;
  EXPECT_NE(script.find(" batch '" + manifest.string() + "' --out '" + (dir_ / "b").string() + "' --checkpoint-every 10\n"),
            std::string::npos) << script;
  expect_failure("batch slurm " + quoted(dir_ / "nope.yaml") + " --out " + quoted(dir_ / "c"), dir_ / "c");
}

// The end-to-end test: a real single-node Slurm from Debian's packages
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
  ::setenv("SLURM_CONF", (cluster / "slurm.conf").c_str(), 1);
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
    for (const char* key : {"name", "status", "frames", "outputs_sha256", "fingerprint"})
      EXPECT_EQ(merged["sequences"][s][key], local["sequences"][s][key]) << s << key;
  expect_same_outputs(dir_ / "local", dir_ / "array", 4);
}

}  // namespace
}  // namespace hypotrack::cli_test
