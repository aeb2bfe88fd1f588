#include "hypotrack/observe/edges.hpp"

#include <fmt/format.h>
#include <opencv2/imgproc.hpp>

#include "hypotrack/util/error.hpp"

namespace hypotrack {

void EdgeOptions::validate() const {
  const auto need = [](bool ok, const char* field, double value) {
    if (!ok) throw Error(fmt::format("edge options: {} = {} is out of range", field, value));
  };
  need(canny_low >= 0.0 && canny_low <= canny_high, "canny_low", canny_low);
  need(canny_high > 0.0, "canny_high", canny_high);
  need(gradient_threshold > 0.0, "gradient_threshold", gradient_threshold);
  need(saturation >= 1 && saturation <= 255, "saturation", saturation);
  need(moving_k > 0.0, "moving_k", moving_k);
  need(motion_threshold >= 0 && motion_threshold <= 255, "motion_threshold", motion_threshold);
  need(motion_dilate >= 0 && motion_dilate <= 64, "motion_dilate", motion_dilate);
}

EdgeExtractor::EdgeExtractor(const EdgeOptions& options) : options_(options) { options_.validate(); }

namespace {

// Distance to the nearest edge pixel (L2, 3×3 mask: OpenCV's fast approximation), saturated.
void saturated_distance(const cv::Mat& edges, cv::Mat& scratch, cv::Mat& out, double scale, int saturation) {
  if (cv::countNonZero(edges) == 0) {
    out.create(edges.size(), CV_8U);
    out.setTo(saturation);
    return;
  }
  cv::distanceTransform(~edges, scratch, cv::DIST_L2, cv::DIST_MASK_3);
  scratch.convertTo(out, CV_8U, scale);   // rounds and saturates at 255
  cv::min(out, saturation, out);
}

}  // namespace

std::size_t EdgeExtractor::memory_bytes() const {
  std::size_t n = sizeof(*this);
  for (const cv::Mat* m : {&grey_, &previous_, &moving_, &dist_, &dist_moving_}) n += m->total() * m->elemSize();
  return n;
}

void EdgeExtractor::apply(const cv::Mat& bgr, cv::Mat& edges, cv::Mat& distance) {
  if (bgr.empty() || bgr.type() != CV_8UC3) throw Error("edges: need an 8-bit BGR frame");
  cv::cvtColor(bgr, grey_, cv::COLOR_BGR2GRAY);
  if (options_.method == EdgeMethod::Canny) {
    cv::Canny(grey_, edges, options_.canny_low, options_.canny_high);
  } else {
    cv::Mat gx, gy, magnitude;
    cv::Sobel(grey_, gx, CV_32F, 1, 0);
    cv::Sobel(grey_, gy, CV_32F, 0, 1);
    cv::magnitude(gx, gy, magnitude);
    edges = magnitude > options_.gradient_threshold;
  }
  saturated_distance(edges, dist_, distance, 1.0, options_.saturation);
  if (!options_.moving) return;
  if (!previous_.empty() && previous_.size() == grey_.size()) {
    // Menezes §2.2: moving edges are the edges where the frame changed; D = min(I_DT, K · I'_DT).
    cv::absdiff(grey_, previous_, moving_);
    cv::threshold(moving_, moving_, options_.motion_threshold, 255, cv::THRESH_BINARY);
    if (options_.motion_dilate > 0) {
      const int k = 2 * options_.motion_dilate + 1;
      cv::dilate(moving_, moving_, cv::getStructuringElement(cv::MORPH_ELLIPSE, {k, k}));
    }
    cv::bitwise_and(moving_, edges, moving_);
    if (cv::countNonZero(moving_) > 0) {
      saturated_distance(moving_, dist_, dist_moving_, options_.moving_k, options_.saturation);
      cv::min(distance, dist_moving_, distance);
    }
  }
  grey_.copyTo(previous_);
}

}  // namespace hypotrack
