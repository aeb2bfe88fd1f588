#include "hypotrack/util/atomic_file.hpp"

#include <algorithm>
#include <cerrno>
#include <climits>
#include <cstring>
#include <fstream>
#include <string>
#include <opencv2/imgcodecs.hpp>
#include <fcntl.h>
#include <stdio.h>
#include <sys/stat.h>
#include <sys/uio.h>
#include <system_error>
#include <unistd.h>
#include <vector>

#include "hypotrack/util/error.hpp"
#include "hypotrack/util/temp_folder.hpp"
#include "hypotrack/util/text_file.hpp"

#include <fmt/format.h>

namespace hypotrack {
namespace {

std::filesystem::path temporary_beside(const std::filesystem::path& target) {
  // Keep the extension last so that cv::imwrite still picks the right encoder.
  auto name = "." + target.stem().string() + temporary_suffix() + target.extension().string();
  return target.parent_path() / name;
}

// The C library's reason for the last failed call (ENOSPC, EROFS, ...), when it left one.
std::string with_reason(const char* what) {
  const int e = errno;
  return e != 0 ? std::string(what) + ": " + std::strerror(e) : std::string(what);
}

// A file output may replace a file, never a folder, a device or a FIFO (the rename would put a
// plain file in place of /dev/full, say).
void check_file_target(const std::filesystem::path& target) {
  struct stat st {};
  if (::stat(target.c_str(), &st) != 0) return;   // missing: written fresh
  if (S_ISDIR(st.st_mode)) fail_at(target, 0, "cannot write file: it is a folder");
  if (!S_ISREG(st.st_mode))
    fail_at(target, 0, fmt::format("cannot write file: it is {}", S_ISFIFO(st.st_mode) ? "a FIFO" : S_ISSOCK(st.st_mode) ? "a socket" : "a device"));
}

// rename(2) itself: std::filesystem::rename reports a folder target as "Success".
void rename_into_place(const std::filesystem::path& tmp, const std::filesystem::path& target) {
  errno = 0;
  if (::rename(tmp.c_str(), target.c_str()) != 0) {
    const std::string why = with_reason("cannot write file");
    std::error_code ec;
    std::filesystem::remove(tmp, ec);
    fail_at(target, 0, why);
  }
}

// Writes every byte `iov` names, resuming after short writes (a signal, a nearly full disk).
void write_all(int fd, std::vector<iovec>& iov, const std::filesystem::path& target) {
  std::size_t i = 0;
  while (i < iov.size()) {
    const auto n = static_cast<int>(std::min<std::size_t>(iov.size() - i, IOV_MAX));
    errno = 0;
    const ssize_t written = ::writev(fd, iov.data() + i, n);
    if (written < 0 && errno == EINTR) continue;
    if (written <= 0) fail_at(target, 0, with_reason("write failed"));
    auto left = static_cast<std::size_t>(written);
    for (; i < iov.size() && left >= iov[i].iov_len; ++i) left -= iov[i].iov_len;
    if (left > 0) {
      iov[i].iov_base = static_cast<char*>(iov[i].iov_base) + left;
      iov[i].iov_len -= left;
    }
  }
}

}  // namespace

void write_parts_atomic(const std::filesystem::path& target, std::span<const std::string_view> parts,
                        const std::function<void()>& halfway) {
  // Two runs of iovecs, split at the middle byte.
  std::size_t total = 0;
  for (const auto part : parts) total += part.size();
  std::vector<iovec> first, second;
  std::size_t at = 0;
  for (const auto part : parts) {
    const std::size_t head = std::min(part.size(), total / 2 - std::min(total / 2, at));
    auto* base = const_cast<char*>(part.data());   // iovec is not const; writev only reads
    if (head > 0) first.push_back({base, head});
    if (head < part.size()) second.push_back({base + head, part.size() - head});
    at += part.size();
  }
  check_file_target(target);
  const auto tmp = temporary_beside(target);
  errno = 0;
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) fail_at(target, 0, with_reason("cannot open for writing"));
  bool open = true;
  try {
    write_all(fd, first, target);
    if (halfway) halfway();
    write_all(fd, second, target);
    errno = 0;
    open = false;
    if (::close(fd) != 0) fail_at(target, 0, with_reason("write failed"));
  } catch (...) {
    if (open) ::close(fd);
    std::error_code ec;
    std::filesystem::remove(tmp, ec);
    throw;
  }
  rename_into_place(tmp, target);
}

void write_file_atomic(const std::filesystem::path& target, const std::function<void(std::ostream&)>& write) {
  check_file_target(target);
  const auto tmp = temporary_beside(target);
  try {
    errno = 0;
    std::ofstream out(tmp, std::ios::binary);
    if (!out) fail_at(target, 0, with_reason("cannot open for writing"));
    write(out);
    // The stream buffers, so a full disk may show only when close() flushes.
    out.close();
    if (!out) fail_at(target, 0, with_reason("write failed"));
  } catch (...) {
    std::error_code ec;
    std::filesystem::remove(tmp, ec);
    throw;
  }
  rename_into_place(tmp, target);
}

void write_image_atomic(const std::filesystem::path& target, const cv::Mat& image) { write_images_atomic({{target, image}}); }

void write_images_atomic(const std::vector<std::pair<std::filesystem::path, cv::Mat>>& images) {
  std::vector<std::filesystem::path> written;
  for (const auto& [target, image] : images) check_file_target(target);
  for (const auto& [target, image] : images) {
    written.push_back(temporary_beside(target));
    bool ok = false;
    try {
      ok = cv::imwrite(written.back().string(), image);
    } catch (const cv::Exception&) {
      ok = false;
    }
    if (!ok) {
      std::error_code ec;
      for (const auto& tmp : written) std::filesystem::remove(tmp, ec);
      fail_at(target, 0, "cannot write image");
    }
  }
  for (std::size_t i = 0; i < images.size(); ++i) rename_into_place(written[i], images[i].first);
}

void check_not_an_input(const std::filesystem::path& output, std::span<const std::filesystem::path> inputs) {
  struct stat out{};
  if (::stat(output.c_str(), &out) != 0) return;   // not there yet: no input can be it
  for (const auto& input : inputs) {
    struct stat in{};
    if (::stat(input.c_str(), &in) == 0 && in.st_dev == out.st_dev && in.st_ino == out.st_ino)
      fail_at(output, 0, fmt::format("the output is the input {}; refusing to overwrite it", input.string()));
  }
}

namespace {

constexpr const char* kMarker = ".hypotrack-output";   // holds the name of the command that wrote the folder

std::string read_marker(const std::filesystem::path& dir) {
  try {
    const std::string text = read_text_file(dir / kMarker, text_kind::kOutputMarker);
    return text.substr(0, text.find('\n'));
  } catch (const Error&) {   // missing, a FIFO, a device, too large: not a marker hypotrack wrote
    return {};
  }
}

}  // namespace

OutputFolder::OutputFolder(const std::filesystem::path& target, std::string command, bool force)
    : target_(target), command_(std::move(command)), force_(force) {
  if (target_.filename().empty()) target_ = target_.parent_path();   // "dir/" names dir
  check_replaceable();
  create_output_folder(std::filesystem::absolute(target_).lexically_normal().parent_path());
  temp_.emplace(target_);
  write_file_atomic(temp_->path() / kMarker, [&](std::ostream& s) { s << command_ << '\n'; });
}

void OutputFolder::check_replaceable() const {
  std::error_code ec;
  const auto status = std::filesystem::symlink_status(target_, ec);
  if (!std::filesystem::exists(status)) return;
  if (!std::filesystem::is_directory(status)) fail_at(target_, 0, "the output folder exists already and is not a folder; refusing to replace it");
  if (std::filesystem::is_empty(target_, ec) && !ec) return;
  if (read_marker(target_) != command_)
    fail_at(target_, 0, fmt::format("the output folder exists already and holds files hypotrack {} did not write; refusing "
                                    "to replace it", command_));
  if (!force_) fail_at(target_, 0, fmt::format("the output folder exists already (an earlier hypotrack {} output; --force replaces it)", command_));
}

void OutputFolder::commit() {
  check_replaceable();
  std::error_code ec;
  temp_->commit(std::filesystem::exists(target_, ec));
}

void create_output_folder(const std::filesystem::path& dir) {
  std::error_code ec;
  if (std::filesystem::exists(dir, ec) && !std::filesystem::is_directory(dir, ec))
    fail_at(dir, 0, "cannot create the output folder: a file of that name exists");
  std::filesystem::create_directories(dir, ec);
  if (ec) fail_at(dir, 0, "cannot create the output folder: " + ec.message());
}

}  // namespace hypotrack
