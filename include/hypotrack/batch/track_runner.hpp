#pragma once
// The one implementation of tracking a sequence: `hypotrack track` runs it on one sequence
// without checkpoints (run_track: a CheckpointSink that never checkpoints and prints the
// progress bar), `hypotrack batch` as its SequenceRunner on every sequence of a manifest
// (run_track_sequence), checkpointing Tracker::state() every K frames. Frame reading, corrupt
// frames, warnings, the outputs and summary.json are the same for both:
//   - frames.jsonl is appended frame by frame (a resumed batch cuts it back to the checkpoint);
//   - each frame's overlay is drawn as it is tracked, into segments closed at each checkpoint
//     and joined into overlay_cam<K>.mp4 after the last frame;
//   - motion.bvh and summary.json are written once, after the last frame, from frames.jsonl,
//     so nothing but frames.jsonl and the overlay segments has to survive a resume and memory
//     stays flat however long the sequence.
// With `timings` (track) frames.jsonl's lines carry their "ms" and summary.json the timings,
// memory (peak_rss_mib) and device; without (batch) what a timer or the machine decides is
// left out, so that a killed-and-resumed run is byte-identical to an uninterrupted one (the
// batch's summary has those figures instead).
// With ground truth (a batch sequence's `truth`, else synth's markers.jsonl beside the first
// video when there is one), the per-frame MPJPE (eval/eval.hpp) goes into the outcome, and
// MPJPE, PA-MPJPE and PCK@50mm into the outcome's and summary.json's "error".
// Without a given first pose, init finds it on the first frame (skeleton.bvh, init.json; a resume
// reads skeleton.bvh back) and the first frame searches from it.
// Checkpoint state: {"frames": tracked so far, "tracker": Tracker::state() (track state,
// appearance model, backgrounds, generator), "corrupt_frames": the frames predicted so far,
// "shape_fit": the fit's summary, "overlay_segments": the overlay segments closed}; the
// background models are written straight from the tracker's memory (CheckpointState's blobs).
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "hypotrack/batch/manifest.hpp"
#include "hypotrack/batch/sequence_runner.hpp"
#include "hypotrack/io/frames.hpp"
#include "hypotrack/track/options_schema.hpp"
#include "hypotrack/track/tracker.hpp"

namespace hypotrack::batch {

inline constexpr const char* k_track_runner_id = "track-v1";

// Every option of a run: the tracker's and how the sequence is run. `track`'s flags, a
// manifest's `defaults` and `options` keys and summary.json's fields all come from
// visit_run_options (track/options_schema.hpp).
struct RunOptions {
  TrackerOptions options;
  std::vector<std::string> cameras;   // the calibration's cameras, one video each (select_cameras); empty: all
  bool overlays = true;               // overlay_cam<K>.mp4
  bool overlay_png = false;           // also overlay_cam<K>/NNNNNN.png (NNNNNN: the video frame)
  // A corrupt frame in the middle of a video: "stop" (an Error naming the video and the frame)
  // or "predict" (tracked through from the frames before, with a warning; summary.json lists
  // it under corrupt_frames).
  std::string on_bad_frame = "stop";
  double max_error_mm = 0;            // with ground truth: a frame's MPJPE above it fails the run as a lost track; 0: no limit
  // The keypoint cue's 2D keypoints: "detect" (MoveNet on every frame of every view, in a crop
  // about the tracker's projected estimate; written to keypoints/cam<K>/), "none" (no keypoint
  // cue), or a folder of OpenPose-format files made elsewhere (read_keypoints).
  std::string keypoints = "detect";
  std::string keypoint_model = "thunder";   // MoveNet's, for "detect"
  // Where the first pose is found (no pose given): the person's height for init (InitOptions::height_m).
  double height = 0;
  // And with keypoints none, the motions (BVH files) init's pose library is drawn from
  // (InitOptions::pose_motions); empty: data/mocap's.
  std::vector<std::filesystem::path> init_poses;
  void validate() const;              // throws Error naming the option
};

template <class O, class Visit>
void visit_run_options(O& o, Visit&& visit) {
  visit_tracker_options(o.options, visit);
  visit(OptionField{"cameras",
                    "track with these cameras of the calibration only (names or 1-based numbers, e.g. cam1,cam3), one video "
                    "each in this order (default: all)",
                    {}, {}, {}, false},
        o.cameras);
  visit(OptionField{"overlays", "write overlay_cam<K>.mp4", {}, {}, {}, false}, o.overlays);
  visit(OptionField{"png", "also write overlay_cam<K>/NNNNNN.png", {}, {}, {}, false}, o.overlay_png);
  visit(OptionField{"on-bad-frame", "a corrupt video frame: stop (an error) or predict (track through it)", {"stop", "predict"},
                    {}, {}, false},
        o.on_bad_frame);
  visit(OptionField{"max-error-mm",
                    "with ground truth (a manifest's truth): a frame whose MPJPE exceeds this fails the sequence as a lost track "
                    "(0: no limit)",
                    {}, OptionRange{0}, {}, false},
        o.max_error_mm);
  visit(OptionField{"keypoints",
                    "the keypoint cue's 2D keypoints: detect (MoveNet on each frame, about the projected estimate), "
                    "none (no keypoint cue), or a folder of OpenPose-format keypoint files (docs/keypoints.md)"},
        o.keypoints);
  visit(OptionField{"keypoint-model", "the MoveNet model that keypoints: detect runs", {"thunder", "lightning"}},
        o.keypoint_model);
  visit(OptionField{"height",
                    "with no first pose given: the person's height in metres for init (0: measured from the keypoints, or "
                    "with keypoints none from the foregrounds; 1.70 with one view where they cannot measure it)",
                    {}, OptionRange{0, 2.5}},
        o.height);
  visit(OptionField{"init-poses",
                    "with no first pose given and keypoints none: the motions (BVH files) init draws its library of poses "
                    "from (default: data/mocap's)",
                    {}, {}, {}, false},
        o.init_poses);
}

// The options a map of key → value sets (a manifest's, or `track`'s flags as JSON) on top of
// the defaults, validated. Errors name the key.
RunOptions run_options(const nlohmann::json& given);

// One sequence to track.
struct TrackJob : RunOptions {
  std::string name;                            // warnings name it (a batch's sequence); empty: `command`'s
  std::string command = "track";               // the command a warning names outside a batch (`track`, `init`)
  std::vector<std::filesystem::path> videos;   // one per camera used, in that order
  std::filesystem::path calib;                 // OpenCV YAML, or Qualisys .qca(.txt)
  // The first pose; a skeleton without joints: found on the first frame (init/initialise.hpp),
  // with init_skeleton's lengths when given, else the template's scaled to the person.
  InitialPose init;
  std::filesystem::path init_skeleton;
  FrameRange frames;
  std::filesystem::path out;                   // run_track: the output folder, missing or empty (OutputFolder)
  bool force = false;                          // run_track: or an earlier track output, replaced
  // Ground truth for the error: synth's markers .jsonl or a BVH whose frame k is video frame k.
  std::optional<std::filesystem::path> truth;
  // Diagnostics: the true motion (a BVH, frame k = video frame k), scored each frame into
  // frames.jsonl's "truth"; search-from-truth starts every search from it.
  std::filesystem::path truth_motion;
  bool progress = true;                        // run_track: the progress bar on stderr
};

struct TrackResult {
  SequenceOutcome outcome;
  nlohmann::json summary;                      // what summary.json holds
};

// Tracks `job` into `out_dir` (which exists), from `resume` when given, handing checkpoints to
// `sink`. `timings`: frames.jsonl's "ms", summary.json's timings, memory and device.
TrackResult track_sequence(const TrackJob& job, const std::filesystem::path& out_dir, const std::optional<Checkpoint>& resume,
                           CheckpointSink& sink, bool timings);

// `hypotrack track`: the job into job.out (temp then rename, so it is complete or absent), with
// timings; returns the summary. Throws Error with nothing left at job.out.
nlohmann::json run_track(const TrackJob& job);

// `hypotrack init`: the first pose of the range's first frame found (init/initialise.hpp) and
// refined by that frame's search, as `track` starts itself, into job.out (missing or empty):
// skeleton.bvh (the skeleton at the found pose), pose.json (for track --init), body.yaml (the
// body mapping with the shape fitted there, for track --body), init.json (how it was found) and
// overlay_cam<K>.png. Returns init.json's content.
nlohmann::json run_init(TrackJob job);

// Checks every sequence's options up front and makes `config`, `prior`, `body` and `background`
// absolute (relative to the manifest's folder) and go into more_inputs (fingerprinted); a
// sequence without `truth` gets markers.jsonl beside its first video when there is one.
// Errors name the manifest, the sequence and the key.
void resolve_track_options(Manifest& manifest);

// The batch's SequenceRunner: the sequence's job from its spec, without timings.
SequenceOutcome run_track_sequence(const SequenceSpec& spec, const std::optional<Checkpoint>& resume, CheckpointSink& sink);

}  // namespace hypotrack::batch
