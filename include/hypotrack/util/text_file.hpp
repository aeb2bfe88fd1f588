#pragma once
// The text files hypotrack reads (motions, calibrations, mappings, manifests, configs, poses,
// markers) are checked before anything is read: a folder, a device, a FIFO, a file far larger
// than any of its kind, or binary content is refused at once with the reason, instead of being
// read whole (/dev/zero never ends) and parsed. docs/errors.md lists the kinds and their caps.
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>

namespace hypotrack {

struct TextFileKind {
  std::string_view name;     // "BVH motion", "calibration", ... as messages name it
  std::uintmax_t max_bytes;  // far beyond any real file of the kind
};

namespace text_kind {
inline constexpr std::uintmax_t kMiB = 1 << 20;
// The largest sample motion is 2.4 MB; a 10-minute capture at 120 Hz is about 70 MB.
inline constexpr TextFileKind kBvh{"BVH motion", 512 * kMiB};
inline constexpr TextFileKind kCalibration{"calibration", 16 * kMiB};
inline constexpr TextFileKind kBodyMapping{"body mapping", 16 * kMiB};
inline constexpr TextFileKind kManifest{"batch manifest", 16 * kMiB};
inline constexpr TextFileKind kLikelihoodConfig{"likelihood config", 16 * kMiB};
inline constexpr TextFileKind kClothingPrior{"clothing prior", 16 * kMiB};
inline constexpr TextFileKind kMotionPrior{"motion prior", 256 * kMiB};
inline constexpr TextFileKind kRetargetMapping{"retarget mapping", 16 * kMiB};
inline constexpr TextFileKind kPose{"pose", 16 * kMiB};
inline constexpr TextFileKind kMesh{"mesh", 512 * kMiB};
inline constexpr TextFileKind kTrackSummary{"JSON summary", 256 * kMiB};   // a track's summary.json, a bench report
// One image's OpenPose JSON: a person with face and hands is about 4 KB.
inline constexpr TextFileKind kKeypoints{"keypoint JSON", 4 * kMiB};
// Marker trajectories (OpenSim TRC): 10 minutes of 100 markers at 120 Hz is about 250 MB.
inline constexpr TextFileKind kTrc{"TRC marker", 1024 * kMiB};
// Per-frame records (markers.jsonl, frames.jsonl), read a line at a time.
inline constexpr TextFileKind kRecords{"JSON lines", 4096 * kMiB};
// A batch checkpoint or result: one JSON line, then the models' bytes (7.8 MB with 4 views at 320x240).
inline constexpr TextFileKind kCheckpoint{"checkpoint", 4096 * kMiB};
// The marker file naming the command that wrote an output folder.
inline constexpr TextFileKind kOutputMarker{"output marker", 4096};
// The longest line of a JSON-lines file or a checkpoint's JSON line: a frame's record is a few
// kB, so a longer line is damage, refused once this much is read rather than read whole.
inline constexpr std::size_t kMaxRecordLine = 64 * kMiB;
}  // namespace text_kind

// Throws Error("<path>: <why>") unless `path` is (through symbolic links) a regular file: "no such
// file", "is a folder, not a <what> file", "is a device, not a <what> file" (or a FIFO, a
// socket), "cannot be read (Too many levels of symbolic links)".
void check_regular_file(const std::filesystem::path& path, std::string_view what);

// Whether `path` is, through symbolic links, a folder or a file; false for anything that cannot
// be looked at (a symbolic-link loop, an over-long name), which the reader that follows names.
// std::filesystem's is_directory and exists throw on those instead.
bool is_folder(const std::filesystem::path& path) noexcept;
bool path_exists(const std::filesystem::path& path) noexcept;

// check_regular_file, and a file of at most kind.max_bytes ("is 600 MiB, more than the 512 MiB
// a BVH motion file may be").
void check_text_file(const std::filesystem::path& path, const TextFileKind& kind);

// check_text_file, then the whole file, read a block at a time: a NUL byte is "binary content
// (a NUL byte at offset <n>), not a <kind> file" as soon as its block is read, and a file that
// grows past the cap while it is read (a /proc file reports size 0) is refused all the same.
std::string read_text_file(const std::filesystem::path& path, const TextFileKind& kind);

// check_text_file and the binary check of the first block, then the file open for reading line
// by line (records too many to hold at once) with read_record_line.
std::ifstream open_text_file(const std::filesystem::path& path, const TextFileKind& kind);

// The next line of `in` (without its '\n') into `line`; false at the end of the file. `line_no`
// is the line's number, for the message: a line longer than kMaxRecordLine is
// "<path>:<line_no>: a line of more than 64 MiB, not a <kind> file".
bool read_record_line(std::istream& in, std::string& line, const std::filesystem::path& path, int line_no,
                      const TextFileKind& kind);

// check_text_file, then the whole file, NUL bytes and all (a checkpoint's blobs), its first line
// held to kMaxRecordLine as read_record_line holds every line.
std::string read_binary_file(const std::filesystem::path& path, const TextFileKind& kind);

}  // namespace hypotrack
