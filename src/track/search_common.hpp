#pragma once
// What the optimisers share: the counting, timed objective, state checks, weights and resampling.
#include <chrono>
#include <span>
#include <vector>

#include "hypotrack/track/optimizer.hpp"

namespace hypotrack::track_detail {

using Clock = std::chrono::steady_clock;

// Calls the objective once per batch, counting hypotheses and batches and timing them; a
// non-finite log-likelihood becomes -inf (a hypothesis the optimisers never pick).
class Evaluator {
public:
  Evaluator(const BatchObjective& objective, int dims, OptimizerSummary& summary)
      : objective_(objective), dims_(dims), summary_(summary), start_(Clock::now()) {}
  std::vector<double> operator()(std::span<const double> params);
  // Closes the summary: host time is the wall time outside the objective.
  void finish(double best_score, std::string termination);

private:
  const BatchObjective& objective_;
  int dims_;
  OptimizerSummary& summary_;
  Clock::time_point start_;
};

// Throws Error unless the state's vectors fit the space and its estimate is finite and inside.
void check_state(const SearchSpace& space, const TrackState& state);
// Records a finished frame: previous ← estimate ← result.
void advance(TrackState& state, std::span<const double> result, double score);

// exp(beta · (s − max s)) normalised; -inf scores get weight 0.
std::vector<double> weights_for(std::span<const double> scores, double beta);
// Kish's effective sample size over n: 1 / (n Σ w²) for normalised weights.
double survival_rate(std::span<const double> weights);
// The beta ≥ 0 whose weights keep `survival` of the particles (bisection on a log scale); the
// largest tried when even that keeps more.
double beta_for_survival(std::span<const double> scores, double survival);
// Systematic resampling: n indices, one uniform draw.
std::vector<int> systematic_resample(std::span<const double> weights, int n, Rng& rng);
// Weighted mean of n rows.
std::vector<double> weighted_mean(std::span<const double> rows, std::span<const double> weights, int dims);
int argmax(std::span<const double> scores);

}  // namespace hypotrack::track_detail
