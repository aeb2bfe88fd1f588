#pragma once
// Frames from videos and images, and their undistortion: hypotrack renders with K only, so
// every observed frame is undistorted first (BRIEF §3).
#include <filesystem>
#include <opencv2/core/mat.hpp>
#include <opencv2/videoio.hpp>
#include <string>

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

// Opens a video (or a single image: one frame) and reports its size; throws Error naming the
// file when it is missing or cannot be decoded.
VideoInfo probe_video(const std::filesystem::path& path);

// Frames of a video (or one image) in order, for reading a whole sequence.
class VideoReader {
public:
  explicit VideoReader(const std::filesystem::path& path);   // throws Error like probe_video
  const VideoInfo& info() const { return info_; }
  // The next frame as BGR into `frame`; false after the last one.
  bool read(cv::Mat& frame);
  int next_index() const { return next_; }

private:
  std::filesystem::path path_;
  VideoInfo info_;
  cv::VideoCapture capture_;
  cv::Mat image_;   // the frame of a still image
  int next_ = 0;
};

// Frame `index` (0-based) of a video as BGR, or the image itself for index 0 of an image file.
// Throws Error naming the file for a missing file, an undecodable one, or an index out of range.
cv::Mat read_video_frame(const std::filesystem::path& path, int index);

}  // namespace hypotrack
