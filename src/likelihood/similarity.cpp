#include "hypotrack/likelihood/similarity.hpp"

#include <algorithm>
#include <cmath>

namespace hypotrack {

double bhattacharyya(std::span<const float> p, std::span<const float> q) {
  double sum = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) sum += std::sqrt(double{p[i]} * q[i]);
  return sum;
}

double intersection(std::span<const float> p, std::span<const float> q) {
  double sum = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) sum += std::min(p[i], q[i]);
  return sum;
}

double chi_square_similarity(std::span<const float> p, std::span<const float> q) {
  // ½ Σ (p − q)² / (p + q) lies in [0, 1] for normalised histograms.
  double sum = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double s = double{p[i]} + q[i];
    if (s > 0.0) sum += (double{p[i]} - q[i]) * (double{p[i]} - q[i]) / s;
  }
  return 1.0 - 0.5 * sum;
}

double similarity(Similarity s, std::span<const float> p, std::span<const float> q) {
  switch (s) {
    case Similarity::Bhattacharyya: return bhattacharyya(p, q);
    case Similarity::Intersection: return intersection(p, q);
    case Similarity::ChiSquare: return chi_square_similarity(p, q);
  }
  return 0.0;
}

double similarity_counts(Similarity s, std::span<const std::uint32_t> counts, std::span<const float> q) {
  double n = 0.0;
  for (std::uint32_t c : counts) n += c;
  if (n == 0.0) return 0.0;
  double sum = 0.0;
  for (std::size_t i = 0; i < counts.size(); ++i) {
    const double p = counts[i] / n;
    switch (s) {
      case Similarity::Bhattacharyya: sum += std::sqrt(p * q[i]); break;
      case Similarity::Intersection: sum += std::min(p, double{q[i]}); break;
      case Similarity::ChiSquare:
        if (p + q[i] > 0.0) sum += (p - q[i]) * (p - q[i]) / (p + q[i]);
        break;
    }
  }
  return s == Similarity::ChiSquare ? 1.0 - 0.5 * sum : sum;
}

}  // namespace hypotrack
