#pragma once
// The SequenceRunner `hypotrack batch` uses: the real Tracker (track/tracker.hpp), frame by frame,
// checkpointing Tracker::state() every K frames. A finished sequence's folder holds what
// `hypotrack track` writes (motion.bvh, frames.jsonl, overlay_cam<K>.mp4, summary.json), with
// what a timer or the machine decides left out so that a killed-and-resumed run is
// byte-identical to an uninterrupted one: frames.jsonl lines carry no "ms" object and
// summary.json no timings, memory or device (its thread count follows the Slurm task), which
// the batch's summary holds instead.
//   - frames.jsonl is appended frame by frame (cut back to the checkpoint on resume);
//   - motion.bvh, the overlays and summary.json are written once, after the last frame, from
//     frames.jsonl (the overlays by decoding the videos again), so nothing but frames.jsonl
//     has to survive a resume;
//   - with ground truth (the manifest's `truth`, else synth's markers.jsonl beside the first
//     video when there is one), the per-frame MPJPE (eval/eval.hpp) goes into the outcome, and
//     MPJPE, PA-MPJPE and PCK@50mm into the outcome's and summary.json's "error".
// Checkpoint state: {"frames": tracked so far, "tracker": Tracker::state() (track state,
// appearance model, backgrounds, generator), "corrupt_frames": the frames predicted so far}; the
// background models are written straight from the tracker's memory (CheckpointState's blobs).
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "hypotrack/batch/manifest.hpp"
#include "hypotrack/batch/sequence_runner.hpp"
#include "hypotrack/track/tracker.hpp"

namespace hypotrack::batch {

inline constexpr const char* k_track_runner_id = "track-v1";

// A sequence's `options` map: the `track` options by their flag names without "--"
// (optimizer, optimizer-options, hypotheses, prior, work-size, coarse-work-size, cameras, empty-frames, backend,
// config, seed, on-bad-frame) and the tracker's scale, background-frames and validation, plus `overlays`
// (default true; false: no overlay_cam<K>.mp4) and `max-error-mm` (with ground truth: a frame's
// MPJPE above it fails the sequence as a lost track). Throws Error naming the key.
struct TrackRunOptions {
  TrackerOptions tracker;
  std::vector<std::string> cameras;   // the calibration's cameras, one video each (track --cameras); empty: all
  bool overlays = true;
  double max_error_mm = 0;   // 0: no limit
  // A corrupt frame in a video, as `track --on-bad-frame`: "stop" fails the sequence naming the
  // video and frame; "predict" tracks through it from the frames before (summary.json's corrupt_frames).
  std::string on_bad_frame = "stop";
};
TrackRunOptions track_run_options(const nlohmann::json& options);

// Checks every sequence's options up front and makes `config` and `prior` absolute (relative
// to the manifest's folder) and go into more_inputs (fingerprinted); a sequence without `truth`
// gets markers.jsonl beside its first video when there is one.
// Errors name the manifest, the sequence and the key.
void resolve_track_options(Manifest& manifest);

SequenceOutcome run_track_sequence(const SequenceSpec& spec, const std::optional<Checkpoint>& resume, CheckpointSink& sink);

}  // namespace hypotrack::batch
