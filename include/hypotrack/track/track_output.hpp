#pragma once
// A whole `hypotrack track` run: videos and calibration in, the output folder out (temp then
// rename, so it is complete or absent): motion.bvh, frames.jsonl, overlay_cam<K>.mp4, summary.json.
#include <filesystem>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "hypotrack/io/frames.hpp"
#include "hypotrack/track/tracker.hpp"

namespace hypotrack {

struct TrackJob {
  std::vector<std::filesystem::path> videos;   // one per camera used, in that order
  std::filesystem::path calib;                 // OpenCV YAML, or Qualisys .qca(.txt)
  std::vector<std::string> cameras;            // the calibration's cameras to use (names or 1-based
                                               // numbers, select_cameras); empty: all, in calibration order
  InitialPose init;
  FrameRange frames;
  std::filesystem::path out;                   // missing or empty (OutputFolder)
  bool force = false;                          // or an earlier track output, replaced
  TrackerOptions options;
  bool overlays = true;
  bool overlay_png = false;                    // also overlay_cam<K>/NNNNNN.png (NNNNNN: the video frame)
  bool progress = true;                        // progress bar on stderr
  std::filesystem::path truth;                 // diagnostics: the true motion (synth's truth.bvh, frame k = video
                                               // frame k), scored each frame into frames.jsonl's "truth"
  // A corrupt frame in the middle of a video: "stop" (an Error naming the video and the frame,
  // nothing written) or "predict" (tracked through from the frames before, with a warning;
  // summary.json lists it under corrupt_frames).
  std::string on_bad_frame = "stop";
};

// The cameras `selection` names, in its order: each entry a camera's name or its 1-based number
// in the calibration (e.g. {"cam1", "3"}); empty: all of them. Errors (naming `calib`): an entry
// that is no camera of the calibration, a camera named twice.
std::vector<Camera> select_cameras(std::vector<Camera> cameras, std::span<const std::string> selection,
                                   const std::filesystem::path& calib);
// The cameras' names, as summary.json lists the views (overlay_cam<K> is the K-th of them).
nlohmann::json camera_names(const std::vector<Camera>& cameras);
// File names as a JSON list; null for none (summary.json's "background").
nlohmann::json paths_json(std::span<const std::filesystem::path> paths);
// The selected cameras of the calibration (select_cameras), fitted to the videos, one video per
// camera. Errors: a video count that differs from the camera count, videos of different lengths, a
// video larger than its camera.
std::vector<Camera> cameras_for_videos(const std::filesystem::path& calib, const std::vector<std::filesystem::path>& videos,
                                       std::span<const std::string> selection = {});

// A --background entry: FILE (all its frames), or FILE:A:B[:STEP] for those frames of it, e.g. a
// clip that opens or ends without the person. A FILE that exists as named is taken whole.
std::pair<std::filesystem::path, FrameRange> scene_source(const std::string& entry);

// The background: the mean of the leading `options.empty_frames` frames, or (none) the median of
// `options.background_frames` frames spread over the whole clip (the person moves through it);
// with `options.background`, the mean of each view's empty-scene source instead.
// `empty_frames_name` names that option in the error for too many empty frames.
void learn_background(Tracker& tracker, const std::vector<std::filesystem::path>& videos, const TrackerOptions& options,
                      int frame_count, std::string_view empty_frames_name);

// Runs the job; returns the summary (what summary.json holds). Throws Error with nothing left at `out`.
nlohmann::json run_track(const TrackJob& job);

// Without empty frames each view's background starts from the clip's temporal median, which
// holds a person who stays (docs/tracking-rounds.md, Round 11). For the first frame's record: a warning
// naming the views where the given pose's silhouette is mostly not foreground, or "" if none.
std::string median_start_warning(const FrameRecord& first, const Tracker& tracker);

// The model's part colours blended over `image` and its outline drawn, from a label image (CV_32S).
cv::Mat overlay_image(const cv::Mat& image, const cv::Mat& labels);

// Peak resident set size of this process, MiB.
double peak_rss_mib();

}  // namespace hypotrack
