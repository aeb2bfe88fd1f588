#include "hypotrack/observe/colour_bins.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "hypotrack/util/error.hpp"

namespace hypotrack {
namespace {

// The feature as Roberts defines it, in floating point: binning of r, g in [0, 1] and I in [0, 256).
int reference_bin(int b, int g, int r) {
  const double s = r + g + b;
  const double rc = s > 0 ? r / s : 1.0 / 3.0;
  const double gc = s > 0 ? g / s : 1.0 / 3.0;
  const double intensity = s / 3.0;
  const int rb = std::min(11, static_cast<int>(std::floor(rc * 12.0 + 1e-9)));
  const int gb = std::min(11, static_cast<int>(std::floor(gc * 12.0 + 1e-9)));
  const int ib = static_cast<int>(std::floor(intensity / 32.0));
  return (rb * 12 + gb) * 8 + ib;
}

TEST(ColourBins, EveryColourMatchesTheFloatingPointDefinition) {
  // All 2^24 colours, one per pixel of a 4096 × 4096 image.
  cv::Mat image(4096, 4096, CV_8UC3);
  for (int i = 0; i < 1 << 24; ++i) {
    auto& px = image.at<cv::Vec3b>(i >> 12, i & 4095);
    px = cv::Vec3b(static_cast<std::uint8_t>(i & 255), static_cast<std::uint8_t>((i >> 8) & 255),
                   static_cast<std::uint8_t>(i >> 16));
  }
  const std::vector<std::uint16_t> bins = colour_bin_image(image);
  ASSERT_EQ(bins.size(), std::size_t{1} << 24);
  int mismatches = 0;
  for (int i = 0; i < 1 << 24; ++i) {
    const int b = i & 255, g = (i >> 8) & 255, r = i >> 16;
    if (bins[static_cast<std::size_t>(i)] != reference_bin(b, g, r) && ++mismatches < 5)
      ADD_FAILURE() << "colour (" << b << "," << g << "," << r << "): bin " << bins[static_cast<std::size_t>(i)]
                    << ", expected " << reference_bin(b, g, r);
  }
  EXPECT_EQ(mismatches, 0);
}

TEST(ColourBins, KnownColours) {
  EXPECT_EQ(colour_bin(0, 0, 0), (4 * 12 + 4) * 8 + 0);        // black counts as grey
  EXPECT_EQ(colour_bin(255, 255, 255), (4 * 12 + 4) * 8 + 7);  // white: r = g = 1/3, top intensity
  EXPECT_EQ(colour_bin(0, 0, 255), (11 * 12 + 0) * 8 + 2);     // pure red: r = 1 in the last bin, I = 85
  EXPECT_EQ(colour_bin(0, 255, 0), (0 * 12 + 11) * 8 + 2);
  EXPECT_EQ(colour_bin(255, 0, 0), (0 * 12 + 0) * 8 + 2);
  EXPECT_LT(colour_bin(255, 255, 255), kColourBins);
}

TEST(ColourBins, RejectsWrongImages) {
  EXPECT_THROW(colour_bin_image(cv::Mat()), Error);
  EXPECT_THROW(colour_bin_image(cv::Mat(4, 4, CV_8UC1, cv::Scalar(0))), Error);
  EXPECT_THROW(colour_bin_image(cv::Mat(4, 4, CV_32FC3, cv::Scalar(0))), Error);
}

TEST(ColourBins, RowPaddingIsRespected) {
  cv::Mat big(10, 10, CV_8UC3, cv::Scalar(10, 20, 30));
  const cv::Mat roi = big(cv::Rect(2, 3, 5, 4));  // not continuous
  std::vector<std::uint16_t> bins;
  colour_bin_image(roi, bins);
  ASSERT_EQ(bins.size(), 20u);
  for (auto b : bins) EXPECT_EQ(b, colour_bin(10, 20, 30));
}

}  // namespace
}  // namespace hypotrack
