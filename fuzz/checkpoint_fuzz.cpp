// Batch checkpoint files (batch/checkpoint.hpp) as a resume reads them: the newest checksummed
// checkpoint-NNNNNN.json of a sequence, its envelope checked as batch does (fingerprint,
// next_frame, state, intervals) and the output folder cut back to its file list. The first byte
// picks how the rest is stored: odd, as the checkpoint's body with a valid checksum line (so the
// envelope checks are reached), even, as the raw file (the checksum checks). Each input gets a
// fresh scratch folder holding work/a.txt and work/sub/b.txt.
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <unistd.h>

#include "fuzz_target.hpp"
#include "hypotrack/batch/checkpoint.hpp"

namespace fs = std::filesystem;

namespace {

const fs::path& scratch_dir() {
  static const fs::path p = fs::temp_directory_path() / ("hypotrack-checkpoint-fuzz-" + std::to_string(getpid()));
  static const int cleanup = std::atexit([] { fs::remove_all(p); });
  (void)cleanup;
  return p;
}

void write(const fs::path& path, std::string_view bytes) {
  std::ofstream(path, std::ios::binary | std::ios::trunc).write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const fs::path& dir = scratch_dir();
  fs::remove_all(dir);
  fs::create_directories(dir / "work" / "sub");
  write(dir / "work" / "a.txt", "0123456789");
  write(dir / "work" / "sub" / "b.txt", "01234");
  const std::string_view body(reinterpret_cast<const char*>(data) + 1, size - 1);
  if (data[0] % 2 == 1)
    hypotrack::batch::write_checksummed(dir / "checkpoint-000001.json", std::string(body));
  else
    write(dir / "checkpoint-000001.json", body);
  return hypotrack::fuzz::accept_or_error(data, size, [&](std::string_view) {
    std::vector<std::string> notes;
    hypotrack::batch::CheckpointStore(dir).newest_usable(
        [&](const nlohmann::json& envelope, std::string& why) {
          return hypotrack::batch::resumable(envelope, "fp", dir / "work", why);
        },
        notes);
  });
}
