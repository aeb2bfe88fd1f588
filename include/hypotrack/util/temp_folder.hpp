#pragma once
// Temporary outputs beside their target, named ".<name>.tmp<PID>@<host>" (files keep their
// extension last: ".<stem>.tmp<PID>@<host><ext>"), so that what a killed process left behind
// can be told from what a live one is writing: remove_stale_temporaries removes those of
// processes that are no longer alive on this host, and a TempFolder removes its own at once on
// SIGINT or SIGTERM.
#include <filesystem>
#include <string>

#include "hypotrack/util/error.hpp"

namespace hypotrack {

// ".tmp<PID>@<host>" for this process (the host name up to its first dot, as letters, digits and '-').
std::string temporary_suffix();

// Removes every ".<name>.tmp<PID>@<host>[.ext]" entry in `dir` (files and folders) whose host is
// this one and whose process is not alive; leaves everything else. Never throws: a temporary
// that cannot be removed stays for the next run.
void remove_stale_temporaries(const std::filesystem::path& dir);

// SIGINT or SIGTERM arrived while a TempFolder was alive: thrown by TempFolder::throw_if_interrupted
// (from a command's frame loop), so that unwinding removes the temporary folders; the CLI then
// re-raises the signal, and the process ends as killed by it.
class Interrupted : public Error {
public:
  explicit Interrupted(int signal);
  int signal() const { return signal_; }

private:
  int signal_;
};

// A command's output folder, written as a temporary folder beside `target` and renamed into
// place by commit(); removed by the destructor otherwise. Creating one removes the stale
// temporaries beside it (remove_stale_temporaries) and, while any is alive, SIGINT and SIGTERM
// only set a flag (a second one kills as usual): throw_if_interrupted() turns it into Interrupted.
class TempFolder {
public:
  // Throws Error when the parent folder does not exist or the temporary one cannot be created.
  explicit TempFolder(std::filesystem::path target);
  ~TempFolder();
  TempFolder(const TempFolder&) = delete;
  TempFolder& operator=(const TempFolder&) = delete;
  const std::filesystem::path& path() const { return path_; }
  const std::filesystem::path& target() const { return target_; }
  // Renames the folder to the target; `replace`: an existing target is removed first.
  void commit(bool replace = false);
  // Throws Interrupted when SIGINT or SIGTERM arrived since the first live TempFolder was made.
  static void throw_if_interrupted();

private:
  std::filesystem::path target_, path_;
  bool committed_ = false;
};

}  // namespace hypotrack
