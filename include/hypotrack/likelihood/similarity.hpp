#pragma once
// Histogram similarities (Roberts §3.2.2) on normalised histograms, all in [0, 1], 1 = identical.
#include <cstdint>
#include <span>

#include "hypotrack/likelihood/config.hpp"

namespace hypotrack {

double bhattacharyya(std::span<const float> p, std::span<const float> q);   // Σ √(p q)
double intersection(std::span<const float> p, std::span<const float> q);    // Σ min(p, q)
double chi_square_similarity(std::span<const float> p, std::span<const float> q);  // 1 − ½ Σ (p − q)² / (p + q)
double similarity(Similarity s, std::span<const float> p, std::span<const float> q);
// The same between integer counts (normalised by their sum; 0 when it is 0) and a normalised q.
double similarity_counts(Similarity s, std::span<const std::uint32_t> counts, std::span<const float> q);

}  // namespace hypotrack
