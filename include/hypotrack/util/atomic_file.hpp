#pragma once
// Output files appear whole or not at all: everything is written to a temporary file beside
// the target and renamed into place only when writing succeeded.
#include <filesystem>
#include <functional>
#include <iosfwd>
#include <opencv2/core/mat.hpp>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "hypotrack/util/temp_folder.hpp"

namespace hypotrack {

// Calls write(stream) on a temporary file, then renames it to `target`. Throws Error on failure
// and removes the temporary file.
void write_file_atomic(const std::filesystem::path& target, const std::function<void(std::ostream&)>& write);

// The same for bytes that lie in several places (a header, then megabytes of a model's own
// memory): written with writev straight from where they are, no copy through a stream buffer.
// `halfway`, when given, runs once the first half of the bytes is in the temporary file (the
// batch's kill-during-a-write tests).
void write_parts_atomic(const std::filesystem::path& target, std::span<const std::string_view> parts,
                        const std::function<void()>& halfway = {});

// cv::imwrite through a temporary file (the format follows target's extension).
void write_image_atomic(const std::filesystem::path& target, const cv::Mat& image);

// Several images as one unit: every one is encoded to its temporary file first, and only when
// all were written are they renamed into place; on a failure none is (an Error naming it).
void write_images_atomic(const std::vector<std::pair<std::filesystem::path, cv::Mat>>& images);

// Refuses to write `output` when it is one of `inputs` (the same device and inode, so hard
// links, symbolic links and other spellings of a path count too): an Error naming both.
void check_not_an_input(const std::filesystem::path& output, std::span<const std::filesystem::path> inputs);

// A command's output folder, written whole: files go into a fresh temporary folder beside
// `target` and commit() puts it in place. `target` may be missing or an empty folder; with
// `force` it may also be an earlier output of the same command (its marker file names the
// command), which commit() swaps out atomically and then removes. Anything else is refused, up
// front and again at commit(), so that no command deletes what it did not write. Without a
// commit() the temporary folder is removed, also on SIGINT or SIGTERM (TempFolder).
class OutputFolder {
public:
  OutputFolder(const std::filesystem::path& target, std::string command, bool force);
  const std::filesystem::path& path() const { return temp_->path(); }   // where the files go
  const std::filesystem::path& target() const { return target_; }
  void commit();

private:
  void check_replaceable() const;
  std::filesystem::path target_;
  std::string command_;
  bool force_ = false;
  std::optional<TempFolder> temp_;   // the temporary folder: signals and the next run clean it (util/temp_folder.hpp)
};

// Creates the folder `dir` (and its parents) for a command's outputs unless it is there; throws
// Error naming it when it cannot ("a file of that name exists", "Read-only file system", ...).
void create_output_folder(const std::filesystem::path& dir);

}  // namespace hypotrack
