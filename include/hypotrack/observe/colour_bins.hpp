#pragma once
// Colour-bin images of whole frames (the feature itself: colour_feature.hpp).
#include <cstdint>
#include <opencv2/core/mat.hpp>
#include <vector>

#include "hypotrack/observe/colour_feature.hpp"

namespace hypotrack {

// Bin image of an 8-bit BGR frame (CV_8UC3), row-major; `out` is resized (storage reused).
// Throws Error for an empty image or another type.
void colour_bin_image(const cv::Mat& bgr, std::vector<std::uint16_t>& out);
std::vector<std::uint16_t> colour_bin_image(const cv::Mat& bgr);

}  // namespace hypotrack
