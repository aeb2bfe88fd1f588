#include "hypotrack/observe/colour_bins.hpp"

#include <fmt/format.h>

#include "hypotrack/util/error.hpp"

namespace hypotrack {

void colour_bin_image(const cv::Mat& bgr, std::vector<std::uint16_t>& out) {
  if (bgr.empty()) throw Error("colour bins: the image is empty");
  if (bgr.type() != CV_8UC3)
    throw Error(fmt::format("colour bins: expected an 8-bit 3-channel BGR image, got OpenCV type {}", bgr.type()));
  out.resize(static_cast<std::size_t>(bgr.rows) * static_cast<std::size_t>(bgr.cols));
  for (int y = 0; y < bgr.rows; ++y) {
    const std::uint8_t* row = bgr.ptr<std::uint8_t>(y);
    std::uint16_t* dst = out.data() + static_cast<std::size_t>(y) * bgr.cols;
    for (int x = 0; x < bgr.cols; ++x) dst[x] = colour_bin(row[3 * x], row[3 * x + 1], row[3 * x + 2]);
  }
}

std::vector<std::uint16_t> colour_bin_image(const cv::Mat& bgr) {
  std::vector<std::uint16_t> out;
  colour_bin_image(bgr, out);
  return out;
}

}  // namespace hypotrack
