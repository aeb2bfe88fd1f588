#pragma once
// Frames from videos and images, and their undistortion: hypotrack renders with K only, so
// every observed frame is undistorted first.
#include <filesystem>
#include <memory>
#include <optional>
#include <opencv2/core/mat.hpp>
#include <opencv2/videoio.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "hypotrack/model/camera.hpp"

namespace hypotrack {

// Undistortion maps computed once per camera and reused for every frame.
class Undistorter {
public:
  explicit Undistorter(const Camera& camera);
  // The undistorted frame in the same K (bilinear); a copy when the camera has no distortion.
  // Throws Error when the frame's size is not the camera's.
  cv::Mat apply(const cv::Mat& frame) const;

private:
  std::string name_;
  cv::Size size_;
  cv::Mat map_x_, map_y_;   // empty when there is nothing to undo
};

// One-off undistortion of a BGR (or any) frame: cv::undistort with the camera's K and distortion.
cv::Mat undistort_frame(const Camera& camera, const cv::Mat& bgr);

struct VideoInfo {
  int width = 0;
  int height = 0;
  int frame_count = 0;   // as the container reports it
  double fps = 0.0;
};

// A frame range as `--frames A:B[:STEP]` gives it: half-open [start, stop) like a Python slice,
// stop = -1 meaning "to the end". Every field may be left out ("", ":", "10:", ":50", "::2").
struct FrameRange {
  int start = 0;
  int stop = -1;   // -1: to the end of the shortest source
  int step = 1;
  bool contains(int index) const { return index >= start && (stop < 0 || index < stop) && (index - start) % step == 0; }
  std::string to_string() const;   // "A:B:STEP" (B left out when open)
};
// Throws Error for text that is not A:B[:STEP] with 0 <= A, A <= B and STEP >= 1.
FrameRange parse_frame_range(std::string_view text);
// The frame indices of `range` in a sequence of `count` frames; throws Error naming `where` when
// the range selects nothing or runs past the end.
std::vector<int> frame_indices(const FrameRange& range, int count, std::string_view where);

// Opens a video (or a single image: one frame) and reports its size; throws Error naming the
// file when it is missing or cannot be decoded.
VideoInfo probe_video(const std::filesystem::path& path);

// A numbered file name, "frames/img_%04d.png": exactly one %d or %0Nd (N one or two digits),
// '%%' for a '%', and no other '%'. Anything else with a '%' in it ("a%s.png", "100%.png") is
// no pattern but a plain name. The name is built here, never through printf.
class FramePattern {
public:
  static std::optional<FramePattern> parse(std::string_view text);
  std::filesystem::path name(int index) const;

private:
  std::string prefix_, suffix_;   // '%%' already one '%'
  int width_ = 0;                 // zero-padded to this many digits
};

// Frames of a source in order, for reading a whole sequence. A source is a video file (MP4, AVI,
// anything OpenCV's FFmpeg backend decodes), one image (one frame), a folder of images (PNG or
// JPEG, in name order, frame i = the i-th file) or a FramePattern of image files, numbered from
// 0 or from 1, whichever file exists. A path that exists is opened as it is, even when it would
// also read as a pattern.
class VideoReader {
public:
  explicit VideoReader(const std::filesystem::path& path);   // throws Error like probe_video
  const std::filesystem::path& path() const { return path_; }
  const VideoInfo& info() const { return info_; }
  // The next frame as BGR into `frame`; false after the last one. A corrupt video frame in the
  // middle, one that does not decode while a later one does or one FFmpeg decoded with errors
  // (concealing the damage: damaged() is then true), leaves `frame` empty and returns true; a
  // video whose decoding stops before its container's frame count and never recovers (cut short)
  // returns false there.
  bool read(cv::Mat& frame);
  int next_index() const { return next_; }
  bool damaged() const { return damaged_; }   // the last frame read was decoded with errors

private:
  std::filesystem::path path_;
  VideoInfo info_;
  cv::VideoCapture capture_;
  cv::Mat image_;   // the frame of a still image
  cv::Mat ahead_;   // the frame decoded after a run of corrupt ones, returned once they are
  int corrupt_ahead_ = 0;   // corrupt frames still to report before ahead_
  std::vector<std::filesystem::path> files_;   // image sequence (folder or pattern)
  int next_ = 0;
  class DamageCheck;   // FFmpeg's marks of damaged frames, which VideoCapture does not pass on
  bool next_damaged();   // whether the next frame VideoCapture returns is marked damaged
  std::shared_ptr<DamageCheck> damage_;
  bool damage_opened_ = false, damaged_ = false, ahead_damaged_ = false;
};

// Several views read in step by frame index over a frame range: read() returns every view's frame
// of the same index, skipping frames outside the range (decoded, not seeked: exact on every
// codec). The range ends at the stop, or where the shortest source ends. A source whose decoding
// stops before its container's frame count is truncated or corrupt: Error naming the file and the frame.
// A corrupt frame in the middle (VideoReader::read) is an Error naming the file and the frame too,
// unless `keep_corrupt`: then read() returns with that view's frame left empty.
class MultiViewReader {
public:
  MultiViewReader(const std::vector<std::filesystem::path>& sources, FrameRange range = {}, bool keep_corrupt = false);
  int views() const { return static_cast<int>(readers_.size()); }
  const VideoInfo& info(int view) const { return readers_[view].info(); }
  const std::filesystem::path& path(int view) const { return readers_[view].path(); }
  const FrameRange& range() const { return range_; }
  // Fills frames[v] (BGR) and the frame's index; false at the end of the range.
  bool read(std::vector<cv::Mat>& frames, int& index);

private:
  std::vector<VideoReader> readers_;
  FrameRange range_;
  bool keep_corrupt_ = false;
  bool done_ = false;
};

// cv::imread after check_regular_file (util/text_file.hpp): a FIFO or a device named as an image
// is an Error naming it, not a read that never returns. Empty when OpenCV cannot decode it.
cv::Mat read_image(const std::filesystem::path& path, int flags, std::string_view what = "image");

// Frame `index` (0-based) of a video as BGR, or the image itself for index 0 of an image file.
// Throws Error naming the file for a missing file, an undecodable one, or an index out of range.
cv::Mat read_video_frame(const std::filesystem::path& path, int index);

}  // namespace hypotrack
