#pragma once
// What makes a batch resumable: input fingerprints, checksummed checkpoint files (the last
// two kept, so a corrupted newest one falls back to the one before), and snapshots of a
// sequence's output folder (file sizes) that a resume cuts the folder back to.
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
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

// XXH3-128 (xxHash, Debian's libxxhash-dev), streamed: the checksum of checkpoint and result
// files and the outputs' digest. An integrity check against cut or damaged files at memory speed
// (SHA-256 here: 0.6 GB/s with SHA-NI), not a cryptographic one; fingerprints stay SHA-256.
class Xxh128 {
public:
  Xxh128();
  ~Xxh128();
  Xxh128(const Xxh128&) = delete;
  Xxh128& operator=(const Xxh128&) = delete;
  void update(const void* data, std::size_t size);
  void update(std::string_view bytes) { update(bytes.data(), bytes.size()); }
  std::string hex() const;   // 32 hex digits, xxHash's canonical (big-endian) order
private:
  struct State;
  std::unique_ptr<State> state_;
};

// A file (text or binary) followed by a trailer line "#xxh3-128 <hex of everything before it>",
// written temp-then-rename. read_checksummed returns nothing (and why) for a missing, cut or
// altered file; it also reads the "#sha256 <hex>" trailer files had before.
void write_checksummed(const std::filesystem::path& path, const std::string& body);
// The same with the body in parts, written with one writev from where they lie (no copy).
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
  // By value: the binary values are moved out of the envelope, not copied; its {"$ref": i}
  // values are `blobs[i]` (CheckpointState), written from where they lie.
  std::uintmax_t write(nlohmann::json envelope, std::span<const BlobParts> blobs = {});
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

// Fault injection for the kill-and-resume tests (`batch --fault NAME:N`, a hidden option):
// set_fault("NAME:N") makes the N-th call of fault_point(NAME) SIGKILL the process. Named points:
// "frame" (after a frame's outputs), "checkpoint-write" (half-way through writing a checkpoint's
// temporary file), "before-summary" (every sequence finished, summary not yet written).
// "NAME:N:stop" stops it (SIGSTOP) there instead, alive and holding its locks, for a test to
// continue with SIGCONT. Not set: fault_point is a no-op. set_fault throws Error on a bad spec.
void set_fault(std::string_view spec);
void fault_point(std::string_view name);

}  // namespace hypotrack::batch
