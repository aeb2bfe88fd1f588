#include "search_common.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <limits>
#include <numeric>

#include "hypotrack/util/error.hpp"

namespace hypotrack::track_detail {

std::vector<double> Evaluator::operator()(std::span<const double> params) {
  const std::size_t n = params.size() / static_cast<std::size_t>(dims_);
  std::vector<double> scores(n, 0.0);
  const auto t0 = Clock::now();
  objective_(params, scores);
  summary_.objective_ms += std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  summary_.evaluations += static_cast<long long>(n);
  ++summary_.batches;
  for (double& s : scores)
    if (!std::isfinite(s)) s = -std::numeric_limits<double>::infinity();
  return scores;
}

void Evaluator::finish(double best_score, std::string termination) {
  const double total = std::chrono::duration<double, std::milli>(Clock::now() - start_).count();
  summary_.host_ms = std::max(0.0, total - summary_.objective_ms);
  summary_.best_score = best_score;
  summary_.termination = std::move(termination);
}

void check_state(const SearchSpace& space, const TrackState& state) {
  const auto n = static_cast<std::size_t>(space.dims);
  if (state.estimate.size() != n || state.previous.size() != n)
    throw Error(fmt::format("track state: estimate/previous have {}/{} values for a {}-DOF search space",
                            state.estimate.size(), state.previous.size(), space.dims));
  for (std::size_t d = 0; d < n; ++d) {
    const double x = state.estimate[d];
    if (!std::isfinite(x) || !std::isfinite(state.previous[d]))
      throw Error(fmt::format("track state: {} is not finite", space.names[d]));
    if (x < space.lower[d] || x > space.upper[d])
      throw Error(fmt::format("track state: {} = {} is outside its limits [{}, {}]", space.names[d], x, space.lower[d],
                              space.upper[d]));
  }
  if (state.particles.size() != state.particles_previous.size() || state.particles.size() != state.weights.size() * n)
    throw Error(fmt::format("track state: {} particle values, {} previous, {} weights do not fit {} DOFs",
                            state.particles.size(), state.particles_previous.size(), state.weights.size(), space.dims));
}

OptimizerSummary begin_step(const Optimizer& optimizer, const SearchSpace& space, const TrackState& state) {
  check_state(space, state);
  OptimizerSummary summary;
  summary.optimizer = optimizer.name();
  summary.initial_score = NAN;
  return summary;
}

std::vector<double> row(std::span<const double> rows, std::size_t i, std::size_t n) {
  const auto first = rows.begin() + static_cast<std::ptrdiff_t>(i * n);
  return {first, first + static_cast<std::ptrdiff_t>(n)};
}

void advance(TrackState& state, std::span<const double> result, double score) {
  state.previous = state.estimate;
  state.estimate.assign(result.begin(), result.end());
  state.score = score;
  ++state.frame;
}

void advance(TrackState& state, std::vector<double> particles, std::vector<double> weights, std::span<const double> result,
             double score) {
  state.particles = std::move(particles);
  state.weights = std::move(weights);
  advance(state, result, score);
}

std::vector<double> weights_for(std::span<const double> scores, double beta) {
  const double top = *std::max_element(scores.begin(), scores.end());
  std::vector<double> w(scores.size(), 0.0);
  if (!std::isfinite(top)) {   // nothing scored: uniform
    std::fill(w.begin(), w.end(), 1.0 / static_cast<double>(w.size()));
    return w;
  }
  double sum = 0.0;
  for (std::size_t i = 0; i < w.size(); ++i) sum += w[i] = std::isfinite(scores[i]) ? std::exp(beta * (scores[i] - top)) : 0.0;
  for (double& x : w) x /= sum;
  return w;
}

double survival_rate(std::span<const double> weights) {
  double sq = 0.0;
  for (double w : weights) sq += w * w;
  return 1.0 / (static_cast<double>(weights.size()) * sq);
}

double beta_for_survival(std::span<const double> scores, double survival) {
  // The survival rate falls from 1 at beta = 0 as beta grows; bisect log beta.
  double lo = -12.0, hi = 12.0;
  if (survival_rate(weights_for(scores, std::exp(hi))) >= survival) return std::exp(hi);
  for (int i = 0; i < 60; ++i) {
    const double mid = 0.5 * (lo + hi);
    (survival_rate(weights_for(scores, std::exp(mid))) > survival ? lo : hi) = mid;
  }
  return std::exp(0.5 * (lo + hi));
}

std::vector<int> systematic_resample(std::span<const double> weights, int n, Rng& rng) {
  std::vector<int> out(static_cast<std::size_t>(n));
  const double u0 = rng.uniform() / n;
  double cumulative = weights[0];
  std::size_t j = 0;
  for (int i = 0; i < n; ++i) {
    const double u = u0 + static_cast<double>(i) / n;
    while (u > cumulative && j + 1 < weights.size()) cumulative += weights[++j];
    out[static_cast<std::size_t>(i)] = static_cast<int>(j);
  }
  return out;
}

std::vector<double> weighted_mean(std::span<const double> rows, std::span<const double> weights, int dims) {
  std::vector<double> mean(static_cast<std::size_t>(dims), 0.0);
  for (std::size_t i = 0; i < weights.size(); ++i)
    for (std::size_t d = 0; d < mean.size(); ++d) mean[d] += weights[i] * rows[i * mean.size() + d];
  return mean;
}

int argmax(std::span<const double> scores) {
  return static_cast<int>(std::max_element(scores.begin(), scores.end()) - scores.begin());
}

}  // namespace hypotrack::track_detail
