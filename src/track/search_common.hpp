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
  // The prior's prediction from the state's last two estimates.
  std::vector<double> predict(const SearchSpace& space, const TrackState& state) const {
    std::vector<double> predicted(static_cast<std::size_t>(space.dims));
    prior_->predict(space, state.estimate, state.previous, predicted);
    return predicted;
  }

  std::string name_;
  Options o_;
  std::shared_ptr<const MotionPrior> prior_;
};

// Throws Error unless the state's vectors fit the space and its estimate is finite and inside.
void check_state(const SearchSpace& space, const TrackState& state);
// A step's summary before any work: the state checked, the optimiser named.
OptimizerSummary begin_step(const Optimizer& optimizer, const SearchSpace& space, const TrackState& state);
// One step's bookkeeping, set up the same way by every particle optimiser: the state checked, the
// summary with its counting evaluator, the sizes and the state's RNG.
struct StepContext {
  StepContext(const Optimizer& optimizer, const SearchSpace& space, const BatchObjective& objective, TrackState& state,
              int particles)
      : summary(begin_step(optimizer, space, state)), eval(objective, space.dims, summary),
        n(static_cast<std::size_t>(space.dims)), count(static_cast<std::size_t>(particles)), rng(state.rng) {}
  StepContext(const StepContext&) = delete;   // eval refers to summary
  StepContext& operator=(const StepContext&) = delete;

  OptimizerSummary summary;
  Evaluator eval;
  const std::size_t n;       // DOFs
  const std::size_t count;   // particles
  Rng& rng;
};
// Row i of n-wide rows, as a vector.
std::vector<double> row(std::span<const double> rows, std::size_t i, std::size_t n);
// Records a finished frame: previous ← estimate ← result.
void advance(TrackState& state, std::span<const double> result, double score);
// The same for a particle filter, which also keeps its particle set and weights.
void advance(TrackState& state, std::vector<double> particles, std::vector<double> weights, std::span<const double> result,
             double score);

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
