#pragma once
// The real `hypotrack` binary started as a process of its own (stdout and stderr to files), for
// tests that stop, signal or race it; ScopedEnv (scoped_env.hpp) sets what it inherits.
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

extern char** environ;

namespace hypotrack::test {

struct Spawned {
  pid_t pid = -1;
  std::filesystem::path out, err;   // its stdout and stderr
  std::string err_text() const {
    std::ifstream in(err);
    return std::string(std::istreambuf_iterator<char>(in), {});
  }
  std::string out_text() const {
    std::ifstream in(out);
    return std::string(std::istreambuf_iterator<char>(in), {});
  }
  int wait() const {   // its wait status (WIFEXITED, WTERMSIG, ...)
    int status = 0;
    ::waitpid(pid, &status, 0);
    return status;
  }
  bool wait_stopped() const {   // until it stops (SIGSTOP); false when it ended instead
    int status = 0;
    return ::waitpid(pid, &status, WUNTRACED) == pid && WIFSTOPPED(status);
  }
};

// Starts `hypotrack ARGS`, its output into `dir`/<name>.out and .err.
inline Spawned spawn_hypotrack(const std::vector<std::string>& args, const std::filesystem::path& dir, const std::string& name) {
  Spawned p{-1, dir / (name + ".out"), dir / (name + ".err")};
  std::vector<std::string> all = {HYPOTRACK_CLI};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t files;
  posix_spawn_file_actions_init(&files);
  posix_spawn_file_actions_addopen(&files, 1, p.out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&files, 2, p.err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  // SIGINT and SIGTERM at their default, whatever this process inherited (a test runner in the
  // background has SIGINT ignored, and exec keeps that).
  posix_spawnattr_t attributes;
  posix_spawnattr_init(&attributes);
  sigset_t defaults;
  sigemptyset(&defaults);
  sigaddset(&defaults, SIGINT);
  sigaddset(&defaults, SIGTERM);
  posix_spawnattr_setsigdefault(&attributes, &defaults);
  posix_spawnattr_setflags(&attributes, POSIX_SPAWN_SETSIGDEF);
  if (posix_spawn(&p.pid, HYPOTRACK_CLI, &files, &attributes, argv.data(), environ) != 0) p.pid = -1;
  posix_spawnattr_destroy(&attributes);
  posix_spawn_file_actions_destroy(&files);
  return p;
}

}  // namespace hypotrack::test
