#pragma once
// What makes a batch resumable: input fingerprints, checksummed checkpoint files (the last
// two kept, so a corrupted newest one falls back to the one before), and snapshots of a
// sequence's output folder (file sizes) that a resume cuts the folder back to.
#include <cstdint>
#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "hypotrack/batch/sequence_runner.hpp"

namespace hypotrack::batch {

// Size, modification time and the SHA-256 of the first MiB: cheap on long videos, and any
// re-encode, trim or replacement changes at least one of them.
nlohmann::json fingerprint_file(const std::filesystem::path& path);

// SHA-256 over every input's fingerprint, the frames, the init, the options and `runner_id`:
// a sequence restarts from scratch when this changes. `inputs` receives the per-file records.
std::string sequence_fingerprint(const SequenceSpec& spec, const std::string& runner_id, nlohmann::json* inputs = nullptr);

// A file (text or binary) followed by a trailer line "#sha256 <hex of everything before it>", written
// temp-then-rename. read_checksummed returns nothing (and why) for a missing, cut or altered file.
void write_checksummed(const std::filesystem::path& path, const std::string& body);
// The same with the body in parts, written one after another (megabytes are not copied into one string).
void write_checksummed(const std::filesystem::path& path, std::span<const std::string_view> parts);
std::optional<std::string> read_checksummed(const std::filesystem::path& path, std::string& why);

// The regular files under `dir` with their sizes, by relative path.
nlohmann::json snapshot_files(const std::filesystem::path& dir);
// Cuts `dir` back to `snapshot`: longer files truncated, files not in it removed. False (and
// why) when a file is shorter than recorded or missing, i.e. the outputs cannot be restored.
bool restore_files(const std::filesystem::path& dir, const nlohmann::json& snapshot, std::string& why);
// Whether a checkpoint's envelope can resume the sequence: its fingerprint is `fingerprint`,
// next_frame, state and files are there and well-formed, and `work` is cut back to its files.
bool resumable(const nlohmann::json& envelope, const std::string& fingerprint, const std::filesystem::path& work,
               std::string& why);

// Numbered checkpoint files of one sequence (checkpoint-000001.json, ...) in one folder. Each is
// checksummed (write_checksummed): one line of JSON, the envelope with its binary values (JSON
// binary, e.g. the background models) replaced by {"$blob": [offset, size]}, then those bytes.
class CheckpointStore {
public:
  explicit CheckpointStore(std::filesystem::path dir) : dir_(std::move(dir)) {}
  // Writes the next number, then removes all but the newest two; returns the file's bytes.
  // By value: the blobs are moved out of the envelope, not copied.
  std::uintmax_t write(nlohmann::json envelope);
  struct Loaded {
    nlohmann::json envelope;
    std::filesystem::path file;
  };
  // The newest checkpoint that reads back intact and that `usable` accepts; every one passed
  // over is described in `notes` ("checkpoint-000003.json: checksum mismatch").
  std::optional<Loaded> newest_usable(const std::function<bool(const nlohmann::json&, std::string& why)>& usable,
                                      std::vector<std::string>& notes) const;
  void clear() const;

private:
  std::vector<std::pair<int, std::filesystem::path>> files() const;   // newest first
  std::filesystem::path dir_;
};

// Fault injection for the kill-and-resume tests: HYPOTRACK_FAULT="NAME:N" makes the N-th call
// of fault_point(NAME) SIGKILL the process. Named points: "frame" (after a frame's outputs),
// "checkpoint-write" (half-way through writing a checkpoint's temporary file), "before-summary"
// (every sequence finished, summary not yet written). Unset: a no-op.
void fault_point(std::string_view name);

}  // namespace hypotrack::batch
