// Real `hypotrack batch` processes sharing one --out (the example manifest's two 80x60 walks): a
// second run of the same shard beside a live one refuses in one line naming it; the shards of a
// Slurm array run side by side; a finished sequence whose outputs were deleted or altered is
// tracked again, to the same bytes.
#include <gtest/gtest.h>
#include <fmt/format.h>
#include <signal.h>

#include "cli/cli_fixture.hpp"
#include "spawn.hpp"

namespace hypotrack::cli_test {
namespace {
namespace fs = std::filesystem;

class BatchProcessTest : public CliTest {
protected:
  std::string manifest() const { return std::string(HYPOTRACK_DATA_DIR) + "/batch/example.yaml"; }
  // A run stopped (SIGSTOP, batch --fault) after its second tracked frame: alive, holding its
  // locks, until SIGCONT.
  test::Spawned stopped_run(std::vector<std::string> args, const std::string& name) const {
    args.insert(args.end(), {"--fault", "frame:2:stop"});
    auto run = test::spawn_hypotrack(args, dir_, name);
    EXPECT_TRUE(run.wait_stopped()) << run.err_text();
    return run;
  }
  static void expect_exit(const test::Spawned& p, int code) {
    const int status = p.wait();
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == code) << "status " << status << "\n" << p.err_text();
  }
};

TEST_F(BatchProcessTest, SecondRunOnAFolderInUseRefuses) {
  const auto out = dir_ / "out";
  const std::vector<std::string> args = {"batch", manifest(), "--out", out.string()};
  const auto first = stopped_run(args, "first");
  const auto second = test::spawn_hypotrack(args, dir_, "second");
  expect_exit(second, 1);
  const std::string err = second.err_text();
  const std::string expected = fmt::format("hypotrack: error: {}: another batch run is writing this folder: pid {} on host ", out.string(), first.pid);
  EXPECT_EQ(err.rfind(expected, 0), 0u) << err;
  EXPECT_NE(err.find(" since 20"), std::string::npos) << err;
  EXPECT_TRUE(err.ends_with(" (hypotrack batch, shard 0/1)\n")) << err;
  EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
  ::kill(first.pid, SIGCONT);
  expect_exit(first, 0);
  const auto summary = nlohmann::json::parse(slurp(out / "summary-0-of-1.json"));
  for (const auto& s : summary["sequences"]) EXPECT_EQ(s["status"], "done") << s;
  // With the first one gone, the folder is free again: everything is done already.
  const auto again = run_json("batch " + manifest() + " --out " + out.string() + " --json");
  for (const auto& s : again["sequences"]) EXPECT_EQ(s["skipped"], true) << s;
}

TEST_F(BatchProcessTest, ShardsShareTheFolder) {
  const auto out = dir_ / "out";
  const auto shard0 = stopped_run({"batch", manifest(), "--out", out.string(), "--shard", "0/2"}, "shard0");
  const auto shard1 = test::spawn_hypotrack({"batch", manifest(), "--out", out.string(), "--shard", "1/2"}, dir_, "shard1");
  expect_exit(shard1, 0);   // while shard 0 holds its own lock and walk_0's
  ::kill(shard0.pid, SIGCONT);
  expect_exit(shard0, 0);
  const auto merged = run_json("batch report " + out.string() + " --json");
  ASSERT_EQ(merged["sequences"].size(), 2u) << merged.dump();
  for (const auto& s : merged["sequences"]) EXPECT_EQ(s["status"], "done") << s;
}

TEST_F(BatchProcessTest, DeletedOrAlteredOutputsAreTrackedAgain) {
  const auto out = dir_ / "out";
  const std::string args = "batch " + manifest() + " --out " + out.string() + " --json";
  const auto ref = run_json(args);
  const std::string motion = slurp(out / "walk_0" / "motion.bvh"), frames = slurp(out / "walk_1_c2f" / "frames.jsonl");
  fs::remove(out / "walk_0" / "motion.bvh");
  std::ofstream(out / "walk_1_c2f" / "frames.jsonl", std::ios::app) << "{}\n";
  const auto r = run(args);
  EXPECT_EQ(r.rc, 0) << r.err;
  EXPECT_NE(r.err.find("batch: walk_0: motion.bvh is missing; tracking it again\n"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("batch: walk_1_c2f: frames.jsonl was changed; tracking it again\n"), std::string::npos) << r.err;
  const auto again = nlohmann::json::parse(r.out);
  for (int s = 0; s < 2; ++s) {
    EXPECT_EQ(again["sequences"][s]["skipped"], false) << s;
    EXPECT_EQ(again["sequences"][s]["outputs_digest"], ref["sequences"][s]["outputs_digest"]) << s;
  }
  EXPECT_EQ(slurp(out / "walk_0" / "motion.bvh"), motion);
  EXPECT_EQ(slurp(out / "walk_1_c2f" / "frames.jsonl"), frames);
}

}  // namespace
}  // namespace hypotrack::cli_test
