#pragma once
// The one seam between the batch machinery and the tracker: a SequenceRunner tracks one
// sequence of a manifest, from the start or from a checkpoint, and hands its state to a
// CheckpointSink every K frames. The batch owns everything else (fingerprints, checkpoint
// files, skipping, failures, shards, reports).
//
// Contract for a runner, so that a run killed at any point and resumed gives byte-identical
// outputs:
//  - it writes only under spec.out_dir, and only by appending to files or by writing whole
//    files once (write_file_atomic); before it calls sink.save() every byte it has written is
//    flushed, since the batch records each file's size with the checkpoint;
//  - a Checkpoint's state holds everything the rest of the run depends on (tracker state,
//    appearance model, RNG state), so resuming from it continues exactly as the uninterrupted
//    run would; the batch has already cut spec.out_dir back to what it was at that checkpoint;
//  - it calls sink.frame_done() after each frame (progress, frames/s, ETA), then, when
//    sink.due(), flushes its files and calls sink.save();
//  - bad input or a lost track throws hypotrack::Error with the reason; the batch records it
//    and goes on with the other sequences.
#include <filesystem>
#include <functional>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "hypotrack/io/frames.hpp"

namespace hypotrack::batch {

struct SequenceSpec {
  std::string name;
  std::vector<std::filesystem::path> videos;       // absolute (resolved against the manifest)
  std::filesystem::path calib;
  std::filesystem::path init_file;                 // a .bvh or a pose .json; empty: found on the first frame
  int init_frame = -1;                             // the BVH frame for a .bvh init, else -1
  std::optional<std::filesystem::path> skeleton;
  FrameRange frames;                               // io/frames.hpp
  std::optional<std::filesystem::path> truth;      // ground truth: a markers .jsonl (synth's) or a .bvh
  nlohmann::json options = nlohmann::json::object();  // the manifest's defaults, then the sequence's own
  std::vector<std::filesystem::path> more_inputs;  // other files the runner reads (config, prior, ground truth): fingerprinted
  std::filesystem::path out_dir;                   // where the runner writes; renamed to <out>/<name> when done
};

struct Checkpoint {
  int next_frame = 0;                              // the first frame still to track
  nlohmann::json state;                            // whatever the runner needs to go on from there
};

// What a runner hands to a checkpoint. `json` may hold JSON binary values (stored as raw blobs)
// and values {"$ref": i}, which stand for blobs[i]: the concatenation of its parts, written
// straight from the runner's memory (megabytes of a model, not copied), so they must stay valid
// and unchanged until save() returns. Read back, both kinds are JSON binary values.
using BlobParts = std::vector<std::span<const std::uint8_t>>;
struct CheckpointState {
  nlohmann::json json;
  std::vector<BlobParts> blobs;
};

class CheckpointSink {
public:
  virtual ~CheckpointSink() = default;
  // Whether to checkpoint after the frame just done: K frames and S seconds since the last
  // checkpoint (or this run's start), the batch's --checkpoint-every and --checkpoint-seconds.
  virtual bool due() const = 0;
  // Saves the checkpoint {next_frame, state()}: `state` is called once, inside the batch's
  // checkpoint timing, so making the state counts as checkpoint time. Throws Error when it
  // cannot be written.
  virtual void save(int next_frame, const std::function<CheckpointState()>& state) = 0;
  // After each frame: `frame` counts from 0 over the sequence, `index` is the video frame,
  // `hypotheses` the frame's scored hypotheses.
  virtual void frame_done(int frame, int total_frames, int index, long long hypotheses) = 0;
};

struct SequenceOutcome {
  int frames = 0;                                  // frames tracked in this run and the ones before it
  std::vector<double> error_mm;                    // per tracked frame, when ground truth exists
  nlohmann::json error;                            // with ground truth: {truth, mpjpe_mm, pa_mpjpe_mm, pck_50mm}; else null
};

using SequenceRunner =
    std::function<SequenceOutcome(const SequenceSpec&, const std::optional<Checkpoint>& resume, CheckpointSink&)>;

}  // namespace hypotrack::batch
