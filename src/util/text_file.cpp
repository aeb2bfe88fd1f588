#include "hypotrack/util/text_file.hpp"

#include <sys/stat.h>

#include <cerrno>
#include <cstring>
#include <fmt/format.h>

#include "hypotrack/util/error.hpp"

namespace hypotrack {
namespace {

constexpr std::size_t kBlock = 1 << 16;

std::string size_text(std::uintmax_t bytes) {
  if (bytes < text_kind::kMiB) return fmt::format("{} bytes", bytes);
  if (bytes % text_kind::kMiB == 0) return fmt::format("{} MiB", bytes / text_kind::kMiB);
  return fmt::format("{:.1f} MiB", static_cast<double>(bytes) / text_kind::kMiB);
}

// `bytes` is the size the file reports, or 0 when it grew past the cap while it was read.
[[noreturn]] void too_large(const std::filesystem::path& path, const TextFileKind& kind, std::uintmax_t bytes) {
  fail_at(path, 0, fmt::format("is {}more than the {} a {} file may be", bytes ? size_text(bytes) + ", " : "",
                               size_text(kind.max_bytes), kind.name));
}

[[noreturn]] void too_long_line(const std::filesystem::path& path, int line_no, const TextFileKind& kind) {
  fail_at(path, line_no, fmt::format("a line of more than {}, not a {} file", size_text(text_kind::kMaxRecordLine), kind.name));
}

// Appends the next block of `in` to `text`: the bytes read, fewer than kBlock at the end.
std::size_t append_block(std::istream& in, std::string& text, const std::filesystem::path& path) {
  const std::size_t start = text.size();
  text.resize(start + kBlock);
  in.read(text.data() + start, static_cast<std::streamsize>(kBlock));
  const auto got = static_cast<std::size_t>(in.gcount());
  text.resize(start + got);
  if (in.bad()) fail_at(path, 0, fmt::format("read error after {} bytes", start + got));
  return got;
}

// Reads the next block of `in` onto `text`; false at the end. Throws on a NUL byte or past the cap.
bool read_block(std::istream& in, std::string& text, const std::filesystem::path& path, const TextFileKind& kind) {
  const std::size_t start = text.size();
  const std::size_t got = append_block(in, text, path);
  if (const auto nul = text.find('\0', start); nul != std::string::npos)
    fail_at(path, 0, fmt::format("binary content (a NUL byte at offset {}), not a {} file", nul, kind.name));
  if (text.size() > kind.max_bytes) too_large(path, kind, 0);
  return got == kBlock;
}

// The file's size, after the checks of check_regular_file.
std::uintmax_t stat_regular(const std::filesystem::path& path, std::string_view what) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) {
    const int err = errno;
    if (err == ENOENT) fail_at(path, 0, "no such file");
    fail_at(path, 0, fmt::format("cannot be read ({})", std::strerror(err)));
  }
  const char* article = !what.empty() && std::string_view("aeiou").find(what.front()) != std::string_view::npos ? "an" : "a";
  if (S_ISDIR(st.st_mode)) fail_at(path, 0, fmt::format("is a folder, not {} {} file", article, what));
  if (!S_ISREG(st.st_mode)) {
    const char* kind = S_ISFIFO(st.st_mode) ? "a FIFO" : S_ISSOCK(st.st_mode) ? "a socket" : "a device";
    fail_at(path, 0, fmt::format("is {}, not {} {} file", kind, article, what));
  }
  return static_cast<std::uintmax_t>(st.st_size);
}

std::ifstream open_checked(const std::filesystem::path& path, const TextFileKind& kind) {
  check_text_file(path, kind);
  std::ifstream in(path, std::ios::binary);
  if (!in) fail_at(path, 0, fmt::format("cannot be read ({})", std::strerror(errno)));
  return in;
}

}  // namespace

void check_regular_file(const std::filesystem::path& path, std::string_view what) { stat_regular(path, what); }

bool is_folder(const std::filesystem::path& path) noexcept {
  std::error_code ec;
  return std::filesystem::is_directory(path, ec);
}

bool path_exists(const std::filesystem::path& path) noexcept {
  std::error_code ec;
  return std::filesystem::exists(path, ec);
}

void check_text_file(const std::filesystem::path& path, const TextFileKind& kind) {
  const std::uintmax_t size = stat_regular(path, kind.name);
  if (size > kind.max_bytes) too_large(path, kind, size);
}

std::string read_text_file(const std::filesystem::path& path, const TextFileKind& kind) {
  std::ifstream in = open_checked(path, kind);
  std::string text;
  while (read_block(in, text, path, kind)) {
  }
  return text;
}

std::ifstream open_text_file(const std::filesystem::path& path, const TextFileKind& kind) {
  std::ifstream in = open_checked(path, kind);
  std::string first;
  read_block(in, first, path, kind);
  in.clear();
  in.seekg(0);
  return in;
}

bool read_record_line(std::istream& in, std::string& line, const std::filesystem::path& path, int line_no,
                      const TextFileKind& kind) {
  line.clear();
  std::streambuf* buffer = in.rdbuf();
  for (int c = buffer->sbumpc();; c = buffer->sbumpc()) {
    if (c == std::char_traits<char>::eof()) {
      in.setstate(std::ios::eofbit);
      return !line.empty();
    }
    if (c == '\n') return true;
    if (line.size() >= text_kind::kMaxRecordLine) too_long_line(path, line_no, kind);
    line.push_back(static_cast<char>(c));
  }
}

std::string read_binary_file(const std::filesystem::path& path, const TextFileKind& kind) {
  std::ifstream in = open_checked(path, kind);
  std::string text;
  bool first_line_ended = false;
  for (bool more = true; more;) {
    const std::size_t start = text.size();
    const std::size_t got = append_block(in, text, path);
    if (text.size() > kind.max_bytes) too_large(path, kind, 0);
    first_line_ended = first_line_ended || text.find('\n', start) != std::string::npos;
    if (!first_line_ended && text.size() > text_kind::kMaxRecordLine) too_long_line(path, 1, kind);
    more = got == kBlock;
  }
  return text;
}

}  // namespace hypotrack
