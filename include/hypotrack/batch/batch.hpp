#pragma once
// `hypotrack batch`: every sequence of a manifest (or of one shard of it) through a
// SequenceRunner, resumable and failure-tolerant. Layout under the output folder:
//   <out>/<name>/                 a finished sequence's outputs (renamed into place when done)
//   <out>/.batch/<name>/          its state: checkpoints, result.json, work/ (outputs in progress)
//   <out>/summary-<i>-of-<n>.json this shard's summary
//   <out>/summary.json, report.html  the whole batch's (written by an unsharded run, or by
//                                 `batch report` from the shards' summaries)
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "hypotrack/batch/manifest.hpp"
#include "hypotrack/batch/sequence_runner.hpp"

namespace hypotrack::batch {

struct Shard {
  int index = 0;
  int count = 1;
};

Shard parse_shard(const std::string& text);   // "i/n" with 0 <= i < n; throws Error
// SLURM_ARRAY_TASK_ID − SLURM_ARRAY_TASK_MIN of SLURM_ARRAY_TASK_COUNT, when all are set.
std::optional<Shard> shard_from_environment();
// The manifest indices a shard runs: every n-th sequence from the i-th, so shards stay
// balanced however the manifest is ordered and the split depends on nothing but (i, n).
std::vector<std::size_t> shard_sequences(std::size_t sequences, const Shard& shard);

struct BatchOptions {
  std::filesystem::path out;
  Shard shard;
  int jobs = 1;                      // sequences tracked at once
  // A checkpoint once K frames and S seconds have passed since the last one: K bounds the frames a
  // kill loses, S the checkpoints' share of the time for a tracker that is fast per frame.
  int checkpoint_every = 25;         // K frames
  double checkpoint_seconds = 10;    // S
  std::string runner_id = "unnamed"; // part of every fingerprint: a different runner restarts
  bool progress = true;              // progress lines on stderr
  void validate() const;             // throws Error naming the bad field
};

// Runs the shard; returns its summary (also written to <out>/summary-<i>-of-<n>.json).
// Sequence failures are recorded in it, not thrown; Error only for what stops the whole batch
// (options, an unwritable output folder).
nlohmann::json run_batch(const Manifest& manifest, const BatchOptions& options, const SequenceRunner& runner);

}  // namespace hypotrack::batch
