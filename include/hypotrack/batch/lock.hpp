#pragma once
// Who may write where under a batch's output folder: an exclusive flock(2) on a lock file, held
// while the object lives and released by the kernel when the process ends however it ends
// (SIGKILL included), so a killed run never leaves a stale lock. The file says who holds it.
#include <filesystem>
#include <string>

#include "hypotrack/util/error.hpp"

namespace hypotrack::batch {

// The lock is held by another process (or another LockFile of this one): what() is
// "<file>: held by pid P on host H since T (<note>)", holder() the part after "held by".
class LockBusy : public Error {
public:
  LockBusy(const std::filesystem::path& file, std::string holder);
  const std::string& holder() const { return holder_; }

private:
  std::string holder_;
};

class LockFile {
public:
  // Takes the lock on `file` (created when missing) without waiting and writes "pid P on host H
  // since T (<note>)" into it; LockBusy when another holds it, Error when it cannot be opened.
  LockFile(const std::filesystem::path& file, const std::string& note);
  ~LockFile();
  LockFile(const LockFile&) = delete;
  LockFile& operator=(const LockFile&) = delete;

private:
  int fd_ = -1;
};

}  // namespace hypotrack::batch
