#include "hypotrack/batch/lock.hpp"

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <ctime>
#include <fcntl.h>
#include <fmt/format.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

namespace hypotrack::batch {

LockBusy::LockBusy(const std::filesystem::path& file, std::string holder)
    : Error(fmt::format("{}: held by {}", file.string(), holder)), holder_(std::move(holder)) {}

LockFile::LockFile(const std::filesystem::path& file, const std::string& note) {
  // O_NONBLOCK: a FIFO put in the lock's place must not hold the open.
  fd_ = ::open(file.c_str(), O_RDWR | O_CREAT | O_CLOEXEC | O_NONBLOCK, 0644);
  if (fd_ < 0) fail_at(file, 0, std::string("cannot open the lock file: ") + std::strerror(errno));
  struct stat st {};
  if (::fstat(fd_, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd_);
    fd_ = -1;
    fail_at(file, 0, "is not a regular file, so not a lock file");
  }
  if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    const int e = errno;
    // Who holds it: the first line the holder wrote, read from the descriptor already open.
    std::string holder(512, '\0');
    const ssize_t got = e == EWOULDBLOCK ? ::pread(fd_, holder.data(), holder.size(), 0) : 0;
    holder.resize(got > 0 ? static_cast<std::size_t>(got) : 0);
    holder.resize(std::min(holder.size(), holder.find('\n')));
    ::close(fd_);
    fd_ = -1;
    if (e != EWOULDBLOCK) fail_at(file, 0, std::string("cannot lock: ") + std::strerror(e));
    while (!holder.empty() && holder.back() == '\r') holder.pop_back();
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
