#pragma once
// What the optimisers share: the counting, timed objective, state checks, weights and resampling.
#include <chrono>
#include <memory>
#include <span>
#include <string>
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

// What every optimiser holds: its name, validated options and motion prior (constant velocity
// when none is given).
template <class Options>
class OptimizerWith : public Optimizer {
public:
  OptimizerWith(std::string name, const Options& options, std::shared_ptr<const MotionPrior> prior)
      : name_(std::move(name)), o_(options), prior_(prior ? std::move(prior) : make_constant_velocity_prior()) {
    o_.validate();
  }
  std::string name() const override { return name_; }

protected:
  std::string name_;
  Options o_;
  std::shared_ptr<const MotionPrior> prior_;
};

// Throws Error unless the state's vectors fit the space and its estimate is finite and inside.
void check_state(const SearchSpace& space, const TrackState& state);
// A step's summary before any work: the state checked, the optimiser named.
OptimizerSummary begin_step(const Optimizer& optimizer, const SearchSpace& space, const TrackState& state);
// Row i of n-wide rows, as a vector.
std::vector<double> row(std::span<const double> rows, std::size_t i, std::size_t n);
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
