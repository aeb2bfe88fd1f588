#pragma once
// The Bhattacharyya coefficient exactly as every backend computes it, so that their scores agree
// bit for bit and a tracker takes the same path on each (so Embree and Vulkan track to within 1 mm).
// BC_g = Σ_b √(c_b / n) · √ref_b, each term in float (no contraction: the library is built with
// -ffp-contract=off, the kernel's expression is `precise`), rounded to 2^-31 fixed point and
// summed as integers, so the order of the sum (atomics on the GPU) does not matter.
// Mirrors shaders/render.comp's bc_fixed(); change both together.

#include <cmath>
#include <cstdint>

namespace hypotrack::render_detail {

constexpr double kBhattacharyyaScale = 2147483648.0;  // 2^31

inline std::uint32_t bhattacharyya_term_fixed(std::uint32_t count, std::uint32_t n, float sqrt_reference) {
  const float term = std::sqrt(static_cast<float>(count) / static_cast<float>(n)) * sqrt_reference;
  return static_cast<std::uint32_t>(term * static_cast<float>(kBhattacharyyaScale) + 0.5f);
}

inline float bhattacharyya_from_fixed(std::uint32_t sum) {
  return static_cast<float>(sum / kBhattacharyyaScale);
}

}  // namespace hypotrack::render_detail
