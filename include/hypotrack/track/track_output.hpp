#pragma once
// What a tracked sequence's outputs are made with (batch/track_runner.hpp runs the sequence):
// the cameras of the videos, the background, overlays, the output folder (temp then rename, so
// it is complete or absent), the progress bar and memory figures.
#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "hypotrack/io/frames.hpp"
#include "hypotrack/track/tracker.hpp"

namespace hypotrack {

// The cameras `selection` names, in its order: each entry a camera's name or its 1-based number
// in the calibration (e.g. {"cam1", "3"}); empty: all of them. Errors (naming `calib`): an entry
// that is no camera of the calibration, a camera named twice.
std::vector<Camera> select_cameras(std::vector<Camera> cameras, std::span<const std::string> selection,
                                   const std::filesystem::path& calib);
// The cameras' names, as summary.json lists the views (overlay_cam<K> is the K-th of them).
nlohmann::json camera_names(const std::vector<Camera>& cameras);
// The selected cameras of the calibration (select_cameras), fitted to the videos, one video per
// camera. Errors: a video count that differs from the camera count, videos of different lengths, a
// video larger than its camera.
std::vector<Camera> cameras_for_videos(const std::filesystem::path& calib, const std::vector<std::filesystem::path>& videos,
                                       std::span<const std::string> selection = {});

// A --background entry: FILE (all its frames), or FILE:A:B[:STEP] for those frames of it, e.g. a
// clip that opens or ends without the person. A FILE that exists as named is taken whole.
std::pair<std::filesystem::path, FrameRange> scene_source(const std::string& entry);

// Where the person may be in frames of one view (one CV_8U mask each, non-zero there), for the
// median background to leave out: e.g. about the keypoints a detector finds.
using PersonMasks = std::function<std::vector<cv::Mat>(int view, std::span<const cv::Mat> frames)>;
// The median background takes at most this many frames when it leaves the person out (each
// costs a detection).
inline constexpr int k_masked_background_frames = 12;

// The background: the mean of the leading `options.empty_frames` frames, or (none) the median of
// `options.background_frames` frames spread over the whole clip (the person moves through it),
// with `person` the median of each pixel over the frames where the person is not
// (k_masked_background_frames of them at most); with `options.background`, the mean of each
// view's empty-scene source instead. Errors name the option.
void learn_background(Tracker& tracker, const std::vector<std::filesystem::path>& videos, const TrackerOptions& options,
                      int frame_count, const PersonMasks& person = {});
// The same into other observers (init's, before there is a tracker): each view's frames, mode
// and person masks as Tracker::initialise_background takes them.
using BackgroundSink =
    std::function<void(int view, std::span<const cv::Mat> frames, BackgroundInit mode, std::span<const cv::Mat> person)>;
void learn_background(const BackgroundSink& sink, const std::vector<std::filesystem::path>& videos, const TrackerOptions& options,
                      int frame_count, const PersonMasks& person = {});

// Without empty frames each view's background starts from the clip's temporal median, which
// holds a person who stays. For the first frame's record: a warning
// naming the views where the given pose's silhouette is mostly not foreground, or "" if none.
std::string median_start_warning(const FrameRecord& first, const Tracker& tracker);

// The model's part colours blended over `image` and its outline drawn, from a label image (CV_32S).
cv::Mat overlay_image(const cv::Mat& image, const cv::Mat& labels);

// Peak resident set size of this process, MiB.
double peak_rss_mib();
// Resident set size now, MiB: memory along a sequence, not just its peak.
double current_rss_mib();


// A command's progress on stderr (track's, keypoints'): frame, frames/s, hypotheses/s, ETA;
// one line per frame, rewritten in place on a terminal. `label` starts the line (the command);
// hypotheses < 0 leaves hyp/s out.
class ProgressBar {
public:
  ProgressBar(bool on, int total, std::string label = "track");
  void update(int done, int frame, double seconds, long long hypotheses);
  void end();

private:
  bool on_;
  int total_;
  bool tty_;
  std::string label_;
};

}  // namespace hypotrack
