#include "hypotrack/io/frames.hpp"

#include <algorithm>
#include <fmt/format.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "hypotrack/io/calibration.hpp"
#include "hypotrack/util/error.hpp"

namespace hypotrack {

Undistorter::Undistorter(const Camera& camera) : name_(camera.name), size_(camera.width, camera.height) {
  validate(camera, "undistortion");
  const bool distorted = std::any_of(camera.distortion.begin(), camera.distortion.end(), [](double d) { return d != 0.0; });
  if (!distorted) return;
  // The same maps cv::undistort builds on every call; float maps keep sub-pixel accuracy.
  const cv::Mat k(opencv_camera_matrix(camera));
  cv::initUndistortRectifyMap(k, opencv_distortion(camera), cv::noArray(), k, size_, CV_32FC1, map_x_, map_y_);
}

cv::Mat Undistorter::apply(const cv::Mat& frame) const {
  if (frame.size() != size_)
    throw Error(fmt::format("undistortion: camera '{}' is {}x{} but the frame is {}x{}", name_, size_.width,
                            size_.height, frame.cols, frame.rows));
  if (map_x_.empty()) return frame.clone();
  cv::Mat out;
  cv::remap(frame, out, map_x_, map_y_, cv::INTER_LINEAR, cv::BORDER_CONSTANT);
  return out;
}

cv::Mat undistort_frame(const Camera& camera, const cv::Mat& bgr) { return Undistorter(camera).apply(bgr); }

namespace {

bool is_image(const std::filesystem::path& path) {
  try {
    return cv::haveImageReader(path.string());
  } catch (const cv::Exception&) {
    return false;
  }
}

}  // namespace

VideoReader::VideoReader(const std::filesystem::path& path) : path_(path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) fail_at(path, 0, "no such file");
  if (is_image(path)) {
    image_ = cv::imread(path.string(), cv::IMREAD_COLOR);
    if (image_.empty()) fail_at(path, 0, "cannot decode the image");
    info_ = {image_.cols, image_.rows, 1, 0.0};
    return;
  }
  try {
    capture_.open(path.string(), cv::CAP_FFMPEG);
  } catch (const cv::Exception&) {
    capture_.release();
  }
  if (!capture_.isOpened()) fail_at(path, 0, "cannot open as a video or image (not a video file, or an unsupported codec)");
  info_.width = static_cast<int>(capture_.get(cv::CAP_PROP_FRAME_WIDTH));
  info_.height = static_cast<int>(capture_.get(cv::CAP_PROP_FRAME_HEIGHT));
  info_.frame_count = static_cast<int>(capture_.get(cv::CAP_PROP_FRAME_COUNT));
  info_.fps = capture_.get(cv::CAP_PROP_FPS);
  if (info_.width <= 0 || info_.height <= 0) fail_at(path, 0, "the video reports no frame size");
}

bool VideoReader::read(cv::Mat& frame) {
  if (!image_.empty()) {
    if (next_ > 0) return false;
    frame = image_.clone();
  } else if (!capture_.read(frame) || frame.empty()) {
    return false;
  }
  ++next_;
  return true;
}

VideoInfo probe_video(const std::filesystem::path& path) { return VideoReader(path).info(); }

cv::Mat read_video_frame(const std::filesystem::path& path, int index) {
  VideoReader reader(path);
  const int count = reader.info().frame_count;
  if (index < 0 || (count > 0 && index >= count))
    fail_at(path, 0, fmt::format("frame {} out of range: the file has {} frame{}", index, count, count == 1 ? "" : "s"));
  // Decoding forward is exact on every codec; container seeks can land on a neighbouring frame.
  cv::Mat frame;
  while (reader.next_index() <= index)
    if (!reader.read(frame))
      fail_at(path, 0, fmt::format("frame {} out of range: decoding stopped after {} frames", index, reader.next_index()));
  return frame;
}

}  // namespace hypotrack
