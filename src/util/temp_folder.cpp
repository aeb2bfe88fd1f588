#include "hypotrack/util/temp_folder.hpp"

#include <atomic>
#include <cctype>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <fmt/format.h>
#include <iostream>
#include <mutex>
#include <fcntl.h>
#include <signal.h>
#include <string_view>
#include <utility>
#include <unistd.h>

namespace hypotrack {
namespace fs = std::filesystem;
namespace {

std::string host_name() {
  char buffer[256] = {};
  if (::gethostname(buffer, sizeof buffer - 1) != 0) return "localhost";
  std::string out;
  for (const char* p = buffer; *p && *p != '.'; ++p)
    out += std::isalnum(static_cast<unsigned char>(*p)) || *p == '-' ? *p : '-';
  return out.empty() ? "localhost" : out;
}

const std::string& this_host() {
  static const std::string host = host_name();
  return host;
}

bool process_alive(long pid) { return pid > 0 && (::kill(static_cast<pid_t>(pid), 0) == 0 || errno == EPERM); }

// The PID of ".<name>.tmp<PID>@<host>[.ext]" when <host> is this host's; 0 otherwise.
long temporary_pid(std::string_view name) {
  if (name.size() < 2 || name[0] != '.') return 0;
  const std::string tail = "@" + this_host();
  for (auto at = name.find(".tmp", 1); at != std::string_view::npos; at = name.find(".tmp", at + 1)) {
    std::size_t end = at + 4;
    long pid = 0;
    while (end < name.size() && std::isdigit(static_cast<unsigned char>(name[end])) && pid < 1'000'000'000)
      pid = pid * 10 + (name[end++] - '0');
    if (end == at + 4 || name.compare(end, tail.size(), tail) != 0) continue;
    end += tail.size();
    if (end == name.size() || name[end] == '.') return pid;
  }
  return 0;
}

// SIGINT and SIGTERM while a TempFolder is alive: the signal's number, for the frame loops to see.
std::atomic<int> g_signal{0};
static_assert(std::atomic<int>::is_always_lock_free, "the signal handler stores into it");
std::mutex g_mutex;
int g_live = 0;   // TempFolders alive
struct sigaction g_old_int{}, g_old_term{};

extern "C" void on_signal(int signal) { g_signal.store(signal); }

void install_handlers() {
  struct sigaction action{};
  action.sa_handler = on_signal;
  sigemptyset(&action.sa_mask);
  action.sa_flags = SA_RESETHAND;   // a second signal kills as usual
  for (auto [signal, old] : {std::pair{SIGINT, &g_old_int}, std::pair{SIGTERM, &g_old_term}}) {
    ::sigaction(signal, nullptr, old);
    // An ignored signal stays ignored (a background job's SIGINT, nohup).
    if (old->sa_handler != SIG_IGN) ::sigaction(signal, &action, nullptr);
  }
}

void restore_handlers() {
  ::sigaction(SIGINT, &g_old_int, nullptr);
  ::sigaction(SIGTERM, &g_old_term, nullptr);
}

}  // namespace

std::string temporary_suffix() { return fmt::format(".tmp{}@{}", ::getpid(), this_host()); }

void remove_stale_temporaries(const fs::path& dir) {
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const long pid = temporary_pid(it->path().filename().string());
    if (pid != 0 && pid != ::getpid() && !process_alive(pid)) {
      std::error_code ignored;
      fs::remove_all(it->path(), ignored);
    }
  }
}

Interrupted::Interrupted(int signal)
    : Error(fmt::format("interrupted by {}", signal == SIGINT ? "SIGINT" : "SIGTERM")),
      signal_(signal) {}

TempFolder::TempFolder(fs::path target) : target_(std::move(target)) {
  const auto parent = target_.parent_path().empty() ? fs::path(".") : target_.parent_path();
  std::error_code ec;
  if (!fs::is_directory(parent, ec)) throw Error(fmt::format("{}: the parent folder does not exist", target_.string()));
  remove_stale_temporaries(parent);
  path_ = parent / ("." + target_.filename().string() + temporary_suffix());
  fs::remove_all(path_, ec);
  fs::create_directory(path_, ec);
  if (ec) throw Error(fmt::format("{}: cannot create the output folder: {}", target_.string(), ec.message()));
  const std::lock_guard lock(g_mutex);
  if (g_live++ == 0) install_handlers();
}

TempFolder::~TempFolder() {
  std::error_code ec;
  if (!committed_) fs::remove_all(path_, ec);
  const std::lock_guard lock(g_mutex);
  if (--g_live > 0) return;
  restore_handlers();
  // A signal that came while the folders were alive ends the process now that they are gone,
  // as the signal would have (whether or not a frame loop saw it).
  if (const int signal = g_signal.exchange(0); signal != 0) {
    std::cerr << "hypotrack: error: " << Interrupted(signal).what() << '\n';
    ::signal(signal, SIG_DFL);
    ::raise(signal);
  }
}

void TempFolder::commit(bool replace) {
  // An earlier output is exchanged with the new one in one step, so the target is never missing;
  // the temporary name then holds the earlier output, which the destructor removes.
  errno = 0;
  const int rc = replace ? ::renameat2(AT_FDCWD, path_.c_str(), AT_FDCWD, target_.c_str(), RENAME_EXCHANGE)
                         : ::rename(path_.c_str(), target_.c_str());
  if (rc != 0) throw Error(fmt::format("{}: cannot move the output folder into place: {}", target_.string(), std::strerror(errno)));
  committed_ = !replace;
}

void TempFolder::throw_if_interrupted() {
  if (const int signal = g_signal.load(); signal != 0) throw Interrupted(signal);
}

}  // namespace hypotrack
