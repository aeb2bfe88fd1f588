#include "hypotrack/observe/observer.hpp"

#include <charconv>
#include <chrono>
#include <cmath>
#include <ctime>
#include <fmt/format.h>
#include <opencv2/imgproc.hpp>

#include "hypotrack/observe/colour_bins.hpp"
#include "hypotrack/util/error.hpp"
#include "hypotrack/util/limits.hpp"

namespace hypotrack {
namespace {

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

double process_cpu_ms() {
  timespec ts{};
  ::clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}

cv::Size working_size(const Camera& camera, const ObserverOptions& options) {
  if (options.work_size.width > 0) return options.work_size;
  return {std::max(1, static_cast<int>(std::lround(camera.width * options.scale))),
          std::max(1, static_cast<int>(std::lround(camera.height * options.scale)))};
}

}  // namespace

void ObserverOptions::validate() const {
  if ((work_size.width > 0) != (work_size.height > 0) || work_size.width < 0 || work_size.height < 0)
    throw Error(fmt::format("observer options: work_size {}x{} must have both sides > 0 (or both 0)", work_size.width,
                            work_size.height));
  if (!(scale > 0.0 && scale <= 1.0))
    throw Error(fmt::format("observer options: scale = {} must be in (0, 1]", scale));
  background.validate();
  edge.validate();
}

cv::Size parse_work_size(std::string_view text, std::string_view option) {
  const std::size_t x = text.find('x');
  int w = 0, h = 0;
  const auto parse = [](std::string_view s, int& v) {
    const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
    return ec == std::errc() && end == s.data() + s.size() && v > 0;
  };
  if (x == std::string_view::npos || !parse(text.substr(0, x), w) || !parse(text.substr(x + 1), h))
    throw Error(fmt::format("{} '{}': expected WxH with W, H > 0 (e.g. 640x480)", option, text));
  if (w < kMinWorkSide || h < kMinWorkSide)
    throw Error(fmt::format("{} '{}': below the smallest size, {}x{}", option, text, kMinWorkSide, kMinWorkSide));
  if (w > kMaxImageSide || h > kMaxImageSide)
    throw Error(fmt::format("{} '{}': more than the limit of {} pixels a side (docs/limits.md)", option, text, kMaxImageSide));
  return {w, h};
}

Camera scaled_camera(const Camera& camera, int width, int height) {
  Camera out = camera;
  const double sx = static_cast<double>(width) / camera.width, sy = static_cast<double>(height) / camera.height;
  out.width = width;
  out.height = height;
  out.fx *= sx;
  out.cx *= sx;
  out.fy *= sy;
  out.cy *= sy;
  return out;
}

ViewObserver::ViewObserver(const Camera& calibrated_camera, const ObserverOptions& options)
    : options_(options), calibrated_(calibrated_camera), undistorter_(calibrated_camera),
      background_(options.background), edge_extractor_(options.edge) {
  options_.validate();
  const cv::Size size = working_size(calibrated_, options_);
  if (size.width > calibrated_.width || size.height > calibrated_.height)
    throw Error(fmt::format("observer: working size {}x{} is larger than camera '{}' ({}x{})", size.width, size.height,
                            calibrated_.name, calibrated_.width, calibrated_.height));
  camera_ = scaled_camera(calibrated_, size.width, size.height);
  camera_.distortion = {};   // the working image is undistorted
}

cv::Mat ViewObserver::undistort(const cv::Mat& bgr) {
  if (bgr.empty() || bgr.type() != CV_8UC3)
    throw Error(fmt::format("observer '{}': need an 8-bit BGR frame", calibrated_.name));
  if (bgr.cols != calibrated_.width || bgr.rows != calibrated_.height)
    throw Error(fmt::format("observer: camera '{}' is {}x{} but the frame is {}x{}", calibrated_.name,
                            calibrated_.width, calibrated_.height, bgr.cols, bgr.rows));
  const auto start = Clock::now();
  cv::Mat out = options_.undistort ? undistorter_.apply(bgr) : bgr;
  times_.undistort_ms = ms_since(start);
  return out;
}

cv::Mat ViewObserver::resize_to_work(const cv::Mat& image) {
  const auto start = Clock::now();
  cv::Mat out;
  if (image.size() == work_size())
    out = image;
  else if (2 * work_size().width <= image.cols)
    cv::resize(image, out, work_size(), 0, 0, cv::INTER_AREA);   // area: no aliasing in the bins
  else
    cv::resize(image, out, work_size(), 0, 0, cv::INTER_LINEAR);   // under 2× linear does not alias; area is costly at non-integer factors
  times_.resize_ms += ms_since(start);
  return out;
}

bool ViewObserver::background_at_input() const {
  return options_.foreground_at_input && work_size() != cv::Size(calibrated_.width, calibrated_.height);
}

cv::Mat ViewObserver::background_image_of(const cv::Mat& bgr) {
  const cv::Mat undistorted = undistort(bgr);
  return background_at_input() ? undistorted : resize_to_work(undistorted);
}

cv::Mat ViewObserver::unknown_at_work() const {
  cv::Mat mask = background_.unknown_mask();
  if (mask.size() != work_size()) cv::resize(mask, mask, work_size(), 0, 0, cv::INTER_NEAREST);
  return mask;
}

void ViewObserver::initialise_background(std::span<const cv::Mat> frames, BackgroundInit mode, std::span<const cv::Mat> person) {
  std::vector<cv::Mat> prepared, masks;
  prepared.reserve(frames.size());
  for (const cv::Mat& frame : frames) prepared.push_back(background_image_of(frame));
  for (const cv::Mat& mask : person) {   // as the frames are undistorted and resized; any non-zero stays the person
    cv::Mat bgr, prepared_mask;
    cv::cvtColor(mask, bgr, cv::COLOR_GRAY2BGR);
    cv::cvtColor(background_image_of(bgr), prepared_mask, cv::COLOR_BGR2GRAY);
    masks.push_back(prepared_mask);
  }
  background_.initialise(prepared, mode, masks);
}

void ViewObserver::observe(const cv::Mat& bgr) {
  const auto begin = Clock::now();
  const double cpu_begin = process_cpu_ms();
  times_ = {};
  const cv::Mat undistorted = undistort(bgr);
  working_ = resize_to_work(undistorted);
  auto start = Clock::now();
  double cpu = process_cpu_ms();
  const auto stage_done = [&](double& wall_ms, double& cpu_ms) {
    wall_ms = ms_since(start);
    const double now = process_cpu_ms();
    cpu_ms = now - cpu;
    cpu = now;
    start = Clock::now();
  };
  colour_bin_image(working_, bins_);
  stage_done(times_.bins_ms, times_.bins_cpu_ms);
  if (background_at_input()) {
    // The exact area share (INTER_AREA at any factor), so fractional p_f on the person's outline.
    background_.apply(undistorted, input_probability_, input_mask_);
    cv::resize(input_probability_, probability_, work_size(), 0, 0, cv::INTER_AREA);
    cv::resize(input_mask_, mask_, work_size(), 0, 0, cv::INTER_AREA);
    cv::threshold(mask_, mask_, 127, 255, cv::THRESH_BINARY);
  } else {
    background_.apply(working_, probability_, mask_);
  }
  stage_done(times_.background_ms, times_.background_cpu_ms);
  if (options_.edges) {
    edge_extractor_.apply(working_, edge_map_, edge_distance_);
  } else {
    edge_map_.release();
    edge_distance_.release();
  }
  stage_done(times_.edges_ms, times_.edges_cpu_ms);
  times_.total_ms = ms_since(begin);
  times_.cpu_ms = process_cpu_ms() - cpu_begin;
}

ViewObservation ViewObserver::view() const {
  if (working_.empty()) throw Error(fmt::format("observer '{}': no frame observed yet", calibrated_.name));
  ViewObservation v;
  v.width = working_.cols;
  v.height = working_.rows;
  v.bins = bins_;
  v.foreground = {probability_.ptr<std::uint8_t>(), probability_.total()};
  if (!edge_distance_.empty()) v.edge_distance = {edge_distance_.ptr<std::uint8_t>(), edge_distance_.total()};
  return v;
}

std::size_t ViewObserver::memory_bytes() const {
  std::size_t n = sizeof(*this) + background_.memory_bytes() + edge_extractor_.memory_bytes() +
                  bins_.capacity() * sizeof(std::uint16_t);
  for (const cv::Mat* m : {&working_, &probability_, &mask_, &edge_map_, &edge_distance_, &input_probability_, &input_mask_})
    n += m->total() * m->elemSize();
  return n;
}

void ViewObserver::write_state(cv::FileStorage& fs) const { background_.write(fs, "background"); }

void ViewObserver::read_state(const cv::FileNode& node) {
  background_.read(node["background"]);
  check_restored_size();
}

void ViewObserver::read_state_bytes(std::span<const std::uint8_t> bytes) {
  background_.from_bytes(bytes);
  check_restored_size();
}

void ViewObserver::check_restored_size() const {
  const cv::Size model = background_at_input() ? cv::Size(calibrated_.width, calibrated_.height) : work_size();
  if (background_.size() != model)
    throw Error(fmt::format("observer '{}': the saved background is {}x{}, this observer's model {}x{}", calibrated_.name,
                            background_.size().width, background_.size().height, model.width, model.height));
}

MaskAgreement foreground_agreement(const cv::Mat& foreground, const cv::Mat& mask) {
  if (foreground.empty() || foreground.type() != CV_8U || mask.empty() || mask.type() != CV_8U)
    throw Error("foreground_agreement: the foreground map and the mask must be 8-bit single-channel images");
  cv::Mat truth, p;
  mask.convertTo(truth, CV_32F, 1.0 / 255.0);
  if (truth.size() != foreground.size()) cv::resize(truth, truth, foreground.size(), 0, 0, cv::INTER_AREA);
  foreground.convertTo(p, CV_32F, 1.0 / 255.0);
  const double inter = cv::sum(cv::min(p, truth))[0], uni = cv::sum(cv::max(p, truth))[0];
  return {uni > 0.0 ? inter / uni : 1.0, cv::sum(p)[0], cv::sum(truth)[0]};
}

CoarseObservation::CoarseObservation(const Camera& working_camera, cv::Size size)
    : camera_(scaled_camera(working_camera, size.width, size.height)), size_(size) {
  if (size.width <= 0 || size.height <= 0 || size.width > working_camera.width || size.height > working_camera.height)
    throw Error(fmt::format("observer: coarse size {}x{} is not within the working size {}x{}", size.width, size.height,
                            working_camera.width, working_camera.height));
}

void CoarseObservation::update(const ViewObserver& observer) {
  cv::resize(observer.working_image(), image_, size_, 0, 0, cv::INTER_AREA);
  cv::resize(observer.foreground(), foreground_, size_, 0, 0, cv::INTER_AREA);
  colour_bin_image(image_, bins_);
}

ViewObservation CoarseObservation::view() const {
  ViewObservation v;
  v.width = size_.width;
  v.height = size_.height;
  v.bins = bins_;
  v.foreground = {foreground_.ptr<std::uint8_t>(), foreground_.total()};
  return v;
}

}  // namespace hypotrack
