#include "hypotrack/batch/lock.hpp"

#include <cerrno>
#include <cstring>
#include <ctime>
#include <fcntl.h>
#include <fmt/format.h>
#include <fstream>
#include <sstream>
#include <sys/file.h>
#include <unistd.h>

namespace hypotrack::batch {

LockBusy::LockBusy(const std::filesystem::path& file, std::string holder)
    : Error(fmt::format("{}: held by {}", file.string(), holder)), holder_(std::move(holder)) {}

LockFile::LockFile(const std::filesystem::path& file, const std::string& note) {
  fd_ = ::open(file.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) fail_at(file, 0, std::string("cannot open the lock file: ") + std::strerror(errno));
  if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    const int e = errno;
    ::close(fd_);
    fd_ = -1;
    if (e != EWOULDBLOCK) fail_at(file, 0, std::string("cannot lock: ") + std::strerror(e));
    std::ostringstream text;
    text << std::ifstream(file).rdbuf();
    std::string holder = text.str();
    while (!holder.empty() && (holder.back() == '\n' || holder.back() == '\r')) holder.pop_back();
    // Empty while the holder is between its lock and its write.
    throw LockBusy(file, holder.empty() ? "another process (who is not written yet)" : holder);
  }
  char host[256] = {};
  ::gethostname(host, sizeof host - 1);
  const std::time_t now = std::time(nullptr);
  std::tm utc{};
  ::gmtime_r(&now, &utc);
  char since[32];
  std::strftime(since, sizeof since, "%Y-%m-%dT%H:%M:%SZ", &utc);
  const std::string who = fmt::format("pid {} on host {} since {} ({})\n", ::getpid(), host, since, note);
  // Best effort: the lock is what counts, the text only names its holder.
  if (::ftruncate(fd_, 0) != 0 || ::pwrite(fd_, who.data(), who.size(), 0) != static_cast<ssize_t>(who.size())) {}
}

LockFile::~LockFile() {
  if (fd_ >= 0) ::close(fd_);   // releases the lock; the file stays (removing it would race a new holder)
}

}  // namespace hypotrack::batch
