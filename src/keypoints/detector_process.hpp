#pragma once
// A child process spoken to over pipes (its stdin, stdout and stderr): the detector's Node.js.
// Nothing here can hang: every read and write waits with poll and a timeout, and a child that
// died or closed its end is an Error of one line with its exit status and its last stderr line.
#include <sys/types.h>

#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

namespace hypotrack {

class ChildProcess {
public:
  // Starts `program` (a path, not looked up on PATH) with `args` after argv[0]; `name` starts
  // every error message. Throws Error when it cannot be started.
  ChildProcess(const std::filesystem::path& program, const std::vector<std::string>& args, std::string name);
  // Closes the child's stdin (its signal to end), waits up to 2 s (none after a timeout), then
  // kills it; never throws.
  ~ChildProcess();
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  // All `bytes` to the child's stdin, or an Error (the child ended or closed stdin, or took
  // longer than `timeout_s` to take them).
  void write(const void* data, std::size_t bytes, double timeout_s);
  // Exactly `bytes` from the child's stdout, or an Error (the stream ended, or timeout).
  void read(void* data, std::size_t bytes, double timeout_s);

private:
  enum class Wait { Ready, Closed, TimedOut };
  Wait wait_for(int fd, short events, double deadline_s);
  void drain_stderr();
  [[noreturn]] void fail(const std::string& what);

  std::string name_;
  pid_t pid_ = -1;
  int stdin_ = -1, stdout_ = -1, stderr_ = -1;
  std::string stderr_text_;   // what the child wrote to stderr (its last lines)
  bool hung_ = false;         // it timed out: no grace period at the end
};

}  // namespace hypotrack
