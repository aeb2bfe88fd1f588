#pragma once
// Roberts' colour feature: chromaticity r = R/(R+G+B), g = G/(R+G+B) in 12 bins each
// over [0, 1], intensity I = (R+G+B)/3 in 8 bins over [0, 256);
// bin = (r_bin·12 + g_bin)·8 + i_bin, 0..1151. Black (R+G+B = 0) counts as r = g = 1/3.
//
// Computed in exact integer arithmetic, so every backend and platform agrees:
//   S = R + G + B
//   r_bin = min(11, (12·R) / S), g_bin = min(11, (12·G) / S)   (integer division = floor)
//   black: r_bin = g_bin = 4                                    (floor(12 / 3))
//   i_bin = S / 96                                              (floor(I / 32) = floor(S / 96))
#include <cstdint>

namespace hypotrack {

constexpr int kChromaBins = 12;
constexpr int kIntensityBins = 8;
constexpr int kColourBins = kChromaBins * kChromaBins * kIntensityBins;  // 1152

constexpr std::uint16_t colour_bin(std::uint8_t blue, std::uint8_t green, std::uint8_t red) {
  const int s = int{red} + int{green} + int{blue};
  int r_bin = 4, g_bin = 4;
  if (s > 0) {
    r_bin = (kChromaBins * red) / s;
    g_bin = (kChromaBins * green) / s;
    if (r_bin > kChromaBins - 1) r_bin = kChromaBins - 1;
    if (g_bin > kChromaBins - 1) g_bin = kChromaBins - 1;
  }
  const int i_bin = s / (3 * 256 / kIntensityBins);
  return static_cast<std::uint16_t>((r_bin * kChromaBins + g_bin) * kIntensityBins + i_bin);
}

}  // namespace hypotrack
