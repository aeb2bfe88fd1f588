#pragma once
// Tracking speed on a committed default (`hypotrack bench --track`): a short sequence synthesised
// on the fly from the committed walk as `synth` makes one (the MakeHuman body over a committed
// photograph, written as MP4 to a temporary folder and read back), tracked from its first frame's
// true pose, timed per stage from the tracker's records.
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <string>

#include "hypotrack/track/tracker.hpp"

namespace hypotrack {

struct TrackBenchOptions {
  int views = 4;
  cv::Size size{640, 480};         // input frames
  int frames = 6;                  // the first is the given pose; the rest are searched and timed
  int first = 700, step = 4;       // frames of the committed walk (120 Hz: step 4 is 30 fps)
  int empty_frames = 4;            // leading empty frames the background is learned from
  TrackerOptions tracker;          // work size, optimiser, backend, likelihood config
  // The keypoint cue as track's --keypoints: "detect" (MoveNet in every view and frame, about
  // the projected estimate, timed as its own stage) or "none".
  std::string keypoints = "detect";
  std::string keypoint_model = "thunder";
  void validate() const;           // throws Error naming the field
};

// One JSON object: views, sizes, settings, frames/s and hypotheses/s over the searched frames, ms
// per searched frame by stage (keypoints, observation, rendering, host search, appearance, other), MPJPE
// against the synthesised truth (a sanity check that the timed search tracks), peak RSS of the process (MiB).
nlohmann::json bench_track(const TrackBenchOptions& options);

}  // namespace hypotrack
