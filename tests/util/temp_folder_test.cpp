// Temporary outputs (util/temp_folder.hpp): the stale ones of dead processes are removed at the
// next run, nothing else is; and real `hypotrack track` and `synth` processes stopped by SIGINT or
// SIGTERM remove theirs at once and end as killed by the signal, while one killed by SIGKILL
// leaves its folder for the next run to remove.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fmt/format.h>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "hypotrack/util/temp_folder.hpp"
#include "spawn.hpp"

namespace hypotrack {
namespace {
namespace fs = std::filesystem;

// A PID that is not alive: a child that has exited and been reaped.
pid_t dead_pid() {
  const pid_t child = ::fork();
  if (child == 0) ::_exit(0);
  int status = 0;
  ::waitpid(child, &status, 0);
  return child;
}

std::string host() {
  const std::string suffix = temporary_suffix();   // ".tmp<PID>@<host>"
  return suffix.substr(suffix.find('@') + 1);
}

class TempFolderTest : public ::testing::Test {
protected:
  TempFolderTest() : dir_(fs::temp_directory_path() / fmt::format("hypotrack_temp_folder_{}_{}", ::getpid(), name())) {
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  ~TempFolderTest() override { fs::remove_all(dir_); }
  static std::string name() { return ::testing::UnitTest::GetInstance()->current_test_info()->name(); }

  // The entries of `dir` whose names hold ".tmp": what a run may leave behind.
  static std::vector<std::string> temporaries(const fs::path& dir) {
    std::vector<std::string> out;
    for (const auto& e : fs::directory_iterator(dir))
      if (e.path().filename().string().find(".tmp") != std::string::npos) out.push_back(e.path().filename().string());
    return out;
  }

  std::string err() const { return last_.err_text(); }

  // Starts the command, waits until `ready` (a file in its temporary folder) exists, stops it
  // there (SIGSTOP, so that it cannot finish first), sends `signal`, lets it go on and returns its
  // wait status.
  int interrupt(const std::vector<std::string>& args, const fs::path& target, const std::string& ready, int signal) {
    last_ = test::spawn_hypotrack(args, dir_, "run");
    const pid_t pid = last_.pid;
    const fs::path temp = target.parent_path() / ("." + target.filename().string() + fmt::format(".tmp{}@{}", pid, host()));
    std::error_code ec;
    int status = 0;
    while (!(fs::exists(temp / ready, ec) && fs::file_size(temp / ready, ec) > 0)) {
      if (::waitpid(pid, &status, WNOHANG) == pid) {
        ADD_FAILURE() << "the run ended before its frame loop: " << err();
        return status;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    ::kill(pid, SIGSTOP);
    ::kill(pid, signal);
    ::kill(pid, SIGCONT);
    return last_.wait();
  }

  // A 2-view 160x120 synth walk of 30 frames (2 empty), made once per test process.
  static fs::path sequence_dir() { return fs::temp_directory_path() / fmt::format("hypotrack_temp_folder_seq_{}", ::getpid()); }
  static fs::path sequence() {
    const fs::path seq = sequence_dir();
    if (!fs::exists(seq)) {
      const std::string command =
          fmt::format("'{}' synth --bvh '{}/mocap/cmu_131_01_start_walk_stop.bvh' --frames 700:760:2 --cameras 2 --size 160x120 "
                      "--empty-frames 2 --out '{}' >/dev/null 2>&1",
                      HYPOTRACK_CLI, HYPOTRACK_DATA_DIR, seq.string());
      EXPECT_EQ(std::system(command.c_str()), 0) << command;
    }
    return seq;
  }
  static void TearDownTestSuite() { fs::remove_all(sequence_dir()); }
  static std::vector<std::string> track_args(const fs::path& out) {
    const fs::path seq = sequence();
    return {"track", "--video", (seq / "cam1.mp4").string(), (seq / "cam2.mp4").string(), "--calib", (seq / "calib.yaml").string(), "--init-bvh",
            (seq / "truth.bvh").string() + ":2", "--frames", "2:", "--empty-frames", "2", "--backend", "embree",
            "--keypoints", "none", "--optimizer", "pso", "--optimizer-options", R"({"particles": 8, "generations": 2})", "--out", out.string()};
  }

  fs::path dir_;
  test::Spawned last_;
};

TEST_F(TempFolderTest, RemovesOnlyStaleTemporariesOfThisHost) {
  const pid_t dead = dead_pid();
  const auto make_dir = [&](const std::string& n) { fs::create_directories(dir_ / n / "inside"); };
  const auto make_file = [&](const std::string& n) { std::ofstream(dir_ / n) << "x"; };
  make_dir(fmt::format(".out.tmp{}@{}", dead, host()));              // a dead track's folder: removed
  make_file(fmt::format(".summary.tmp{}@{}.json", dead, host()));    // a dead writer's file: removed
  make_dir(fmt::format(".live.tmp{}@{}", ::getpid(), host()));       // this process's: kept
  make_dir(fmt::format(".init.tmp1@{}", host()));                    // PID 1 is alive: kept
  make_dir(fmt::format(".other.tmp{}@{}x", dead, host()));           // another host's: kept
  make_dir(fmt::format(".old.tmp{}", dead));                         // no host in the name: kept
  make_dir(fmt::format("plain.tmp{}@{}", dead, host()));             // not hidden: not ours, kept
  make_file("summary.json");
  remove_stale_temporaries(dir_);
  std::vector<std::string> left;
  for (const auto& e : fs::directory_iterator(dir_)) left.push_back(e.path().filename().string());
  std::sort(left.begin(), left.end());
  const std::vector<std::string> expected = {fmt::format(".init.tmp1@{}", host()),
                                             fmt::format(".live.tmp{}@{}", ::getpid(), host()),
                                             fmt::format(".old.tmp{}", dead),
                                             fmt::format(".other.tmp{}@{}x", dead, host()),
                                             fmt::format("plain.tmp{}@{}", dead, host()),
                                             "summary.json"};
  EXPECT_EQ(left, expected);
}

TEST_F(TempFolderTest, FolderIsRemovedUnlessCommitted) {
  fs::path path;
  {
    TempFolder folder(dir_ / "a");
    path = folder.path();
    EXPECT_EQ(path.filename().string(), ".a" + temporary_suffix());
    EXPECT_TRUE(fs::is_directory(path));
  }
  EXPECT_FALSE(fs::exists(path));
  {
    TempFolder folder(dir_ / "a");
    std::ofstream(folder.path() / "x") << "x";
    folder.commit();
  }
  EXPECT_TRUE(fs::exists(dir_ / "a" / "x"));
  EXPECT_TRUE(temporaries(dir_).empty());
}

// SIGINT and SIGTERM: the temporary folder goes at once, no output appears, and the process
// ends as killed by that signal (so a shell or a scheduler sees what happened).
TEST_F(TempFolderTest, TrackInterruptedRemovesItsFolder) {
  for (const int signal : {SIGINT, SIGTERM}) {
    const fs::path out = dir_ / fmt::format("track_{}", signal);
    const int status = interrupt(track_args(out), out, "frames.jsonl", signal);
    EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == signal) << "status " << status << "\n" << err();
    EXPECT_NE(err().find(fmt::format("hypotrack: error: interrupted by {}", signal == SIGINT ? "SIGINT" : "SIGTERM")),
              std::string::npos)
        << err();
    EXPECT_FALSE(fs::exists(out));
    EXPECT_EQ(temporaries(dir_), std::vector<std::string>{}) << signal;
  }
}

TEST_F(TempFolderTest, SynthInterruptedRemovesItsFolder) {
  const fs::path out = dir_ / "synth";
  const std::vector<std::string> args = {"synth", "--bvh", std::string(HYPOTRACK_DATA_DIR) + "/mocap/cmu_131_01_start_walk_stop.bvh",
                                         "--frames", "700:900", "--cameras", "1", "--size", "80x60", "--out", out.string()};
  const int status = interrupt(args, out, "calib.yaml", SIGTERM);
  EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGTERM) << "status " << status << "\n" << err();
  EXPECT_FALSE(fs::exists(out));
  EXPECT_EQ(temporaries(dir_), std::vector<std::string>{});
}

// SIGKILL cannot be caught: the folder stays, and the next run beside it removes it.
TEST_F(TempFolderTest, FolderOfAKilledRunGoesAtTheNextRun) {
  const fs::path out = dir_ / "track_kill";
  const int status = interrupt(track_args(out), out, "frames.jsonl", SIGKILL);
  EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL) << status;
  ASSERT_EQ(temporaries(dir_).size(), 1u);
  last_ = test::spawn_hypotrack(track_args(dir_ / "track_next"), dir_, "run");
  const int next = last_.wait();
  ASSERT_TRUE(WIFEXITED(next) && WEXITSTATUS(next) == 0) << err();
  EXPECT_TRUE(fs::exists(dir_ / "track_next" / "motion.bvh"));
  EXPECT_EQ(temporaries(dir_), std::vector<std::string>{});
}

}  // namespace
}  // namespace hypotrack
