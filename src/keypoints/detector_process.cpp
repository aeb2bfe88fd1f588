#include "keypoints/detector_process.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <poll.h>
#include <pthread.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <chrono>
#include <cstring>
#include <thread>

#include "hypotrack/util/error.hpp"
#include "hypotrack/util/temp_folder.hpp"

extern char** environ;

namespace hypotrack {
namespace {

constexpr std::size_t kStderrKept = 4096;   // bytes of the child's stderr kept for messages

double now_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

void close_fd(int& fd) {
  if (fd >= 0) ::close(fd);
  fd = -1;
}

// The last non-empty line of `text`, without its line break.
std::string last_line(const std::string& text) {
  std::size_t end = text.find_last_not_of("\r\n");
  if (end == std::string::npos) return {};
  const std::size_t start = text.find_last_of('\n', end);
  return text.substr(start == std::string::npos ? 0 : start + 1, end - (start == std::string::npos ? 0 : start + 1) + 1);
}

// A write to a pipe whose reader is gone raises SIGPIPE, which would end hypotrack: blocked in
// this thread around the write, and a SIGPIPE it left pending taken away again.
class SigpipeBlock {
public:
  SigpipeBlock() {
    sigemptyset(&pipe_);
    sigaddset(&pipe_, SIGPIPE);
    pthread_sigmask(SIG_BLOCK, &pipe_, &old_);
  }
  ~SigpipeBlock() {
    const timespec zero{};
    while (sigtimedwait(&pipe_, nullptr, &zero) == SIGPIPE) {
    }
    pthread_sigmask(SIG_SETMASK, &old_, nullptr);
  }
  SigpipeBlock(const SigpipeBlock&) = delete;
  SigpipeBlock& operator=(const SigpipeBlock&) = delete;

private:
  sigset_t pipe_, old_;
};

}  // namespace

ChildProcess::ChildProcess(const std::filesystem::path& program, const std::vector<std::string>& args, std::string name)
    : name_(std::move(name)) {
  int in[2], out[2], err[2];
  if (::pipe2(in, O_CLOEXEC) != 0) throw Error(fmt::format("{}: cannot make a pipe: {}", name_, std::strerror(errno)));
  if (::pipe2(out, O_CLOEXEC) != 0) {
    ::close(in[0]), ::close(in[1]);
    throw Error(fmt::format("{}: cannot make a pipe: {}", name_, std::strerror(errno)));
  }
  if (::pipe2(err, O_CLOEXEC) != 0) {
    ::close(in[0]), ::close(in[1]), ::close(out[0]), ::close(out[1]);
    throw Error(fmt::format("{}: cannot make a pipe: {}", name_, std::strerror(errno)));
  }
  // dup2 clears close-on-exec on the child's three ends; every other descriptor closes at exec.
  posix_spawn_file_actions_t files;
  posix_spawn_file_actions_init(&files);
  posix_spawn_file_actions_adddup2(&files, in[0], 0);
  posix_spawn_file_actions_adddup2(&files, out[1], 1);
  posix_spawn_file_actions_adddup2(&files, err[1], 2);
  // Signals at their defaults and none blocked, whatever this thread has (SigpipeBlock).
  posix_spawnattr_t attributes;
  posix_spawnattr_init(&attributes);
  sigset_t none, defaults;
  sigemptyset(&none);
  sigemptyset(&defaults);
  for (const int s : {SIGPIPE, SIGINT, SIGTERM}) sigaddset(&defaults, s);
  posix_spawnattr_setsigmask(&attributes, &none);
  posix_spawnattr_setsigdefault(&attributes, &defaults);
  posix_spawnattr_setflags(&attributes, POSIX_SPAWN_SETSIGMASK | POSIX_SPAWN_SETSIGDEF);
  std::vector<std::string> all = {program.string()};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  const int spawned = posix_spawn(&pid_, program.c_str(), &files, &attributes, argv.data(), environ);
  posix_spawnattr_destroy(&attributes);
  posix_spawn_file_actions_destroy(&files);
  ::close(in[0]), ::close(out[1]), ::close(err[1]);
  stdin_ = in[1], stdout_ = out[0], stderr_ = err[0];
  for (const int fd : {stdin_, stdout_, stderr_}) ::fcntl(fd, F_SETFL, ::fcntl(fd, F_GETFL) | O_NONBLOCK);
  if (spawned != 0) {
    pid_ = -1;
    close_fd(stdin_), close_fd(stdout_), close_fd(stderr_);
    throw Error(fmt::format("{}: cannot start {}: {}", name_, program.string(), std::strerror(spawned)));
  }
}

ChildProcess::~ChildProcess() {
  close_fd(stdin_), close_fd(stdout_), close_fd(stderr_);
  if (pid_ < 0) return;
  const double deadline = now_s() + (hung_ ? 0.0 : 2.0);   // one that timed out is killed at once
  while (::waitpid(pid_, nullptr, WNOHANG) == 0) {
    if (now_s() > deadline) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
}

void ChildProcess::drain_stderr() {
  char buffer[4096];
  while (stderr_ >= 0) {
    const ssize_t n = ::read(stderr_, buffer, sizeof buffer);
    if (n > 0) {
      stderr_text_.append(buffer, static_cast<std::size_t>(n));
      if (stderr_text_.size() > 2 * kStderrKept) stderr_text_.erase(0, stderr_text_.size() - kStderrKept);
    } else if (n == 0 || (errno != EINTR && errno != EAGAIN && errno != EWOULDBLOCK)) {
      close_fd(stderr_);
    } else if (errno != EINTR) {
      return;
    }
  }
}

ChildProcess::Wait ChildProcess::wait_for(int fd, short events, double deadline_s) {
  for (;;) {
    pollfd fds[2] = {{fd, events, 0}, {stderr_, POLLIN, 0}};
    const double left = deadline_s - now_s();
    if (left <= 0) return Wait::TimedOut;
    const int n = ::poll(fds, stderr_ >= 0 ? 2 : 1, static_cast<int>(std::ceil(left * 1000.0)));
    if (n < 0 && errno != EINTR) return Wait::Closed;
    TempFolder::throw_if_interrupted();   // SIGINT or SIGTERM under a command: unwind (the child got it too)
    if (n <= 0) continue;
    if (fds[1].revents != 0) drain_stderr();
    if (fds[0].revents & events) return Wait::Ready;
    if (fds[0].revents & (POLLHUP | POLLERR | POLLNVAL)) return Wait::Closed;
  }
}

void ChildProcess::write(const void* data, std::size_t bytes, double timeout_s) {
  if (stdin_ < 0) fail("its input is closed");
  const SigpipeBlock block;
  const double deadline = now_s() + timeout_s;
  const char* p = static_cast<const char*>(data);
  while (bytes > 0) {
    const Wait w = wait_for(stdin_, POLLOUT, deadline);
    if (w == Wait::TimedOut) hung_ = true, fail(fmt::format("took no input for {:g} s", timeout_s));
    if (w == Wait::Closed) fail("the process ended");
    const ssize_t n = ::write(stdin_, p, bytes);
    if (n < 0 && (errno == EINTR || errno == EAGAIN || errno == EWOULDBLOCK)) continue;
    if (n < 0) fail("the process ended");
    p += n;
    bytes -= static_cast<std::size_t>(n);
  }
}

void ChildProcess::read(void* data, std::size_t bytes, double timeout_s) {
  const double deadline = now_s() + timeout_s;
  char* p = static_cast<char*>(data);
  while (bytes > 0) {
    if (stdout_ < 0) fail("the process ended");
    const Wait w = wait_for(stdout_, POLLIN, deadline);
    if (w == Wait::TimedOut) hung_ = true, fail(fmt::format("no answer within {:g} s", timeout_s));
    const ssize_t n = ::read(stdout_, p, bytes);
    if (n < 0 && (errno == EINTR || errno == EAGAIN || errno == EWOULDBLOCK)) continue;
    if (n <= 0) fail("the process ended");
    p += n;
    bytes -= static_cast<std::size_t>(n);
  }
}

void ChildProcess::fail(const std::string& what) {
  // A child that is ending gets a moment to do so, for its exit status and last words.
  std::string status;
  const double deadline = now_s() + 1.0;
  while (pid_ >= 0) {
    int s = 0;
    const pid_t r = ::waitpid(pid_, &s, WNOHANG);
    if (r == pid_) {
      status = WIFEXITED(s) ? fmt::format(" (exit status {})", WEXITSTATUS(s))
                            : fmt::format(" (killed by signal {})", WIFSIGNALED(s) ? WTERMSIG(s) : 0);
      pid_ = -1;
    } else if (r < 0 || now_s() > deadline) {
      break;
    } else {
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  }
  if (pid_ < 0) {
    while (stderr_ >= 0 && wait_for(stderr_, POLLIN, now_s() + 0.5) == Wait::Ready) drain_stderr();
  } else {
    drain_stderr();
  }
  const std::string line = last_line(stderr_text_);
  throw Error(fmt::format("{}: {}{}{}", name_, what, status, line.empty() ? "" : ": " + line));
}

}  // namespace hypotrack
