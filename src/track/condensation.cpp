// Condensation (Isard & Blake; Sidenbladh §5.3, Jaeggli §3): resample by weight, move each
// particle by a draw from the motion prior, weight by the likelihood, all particles in one batch.
#include <algorithm>
#include <cmath>

#include "search_common.hpp"

namespace hypotrack {
namespace {

using namespace track_detail;

class Condensation final : public OptimizerWith<CondensationOptions> {
public:
  using OptimizerWith::OptimizerWith;

  OptimizerSummary step(const SearchSpace& space, const BatchObjective& objective, TrackState& state) override {
    StepContext ctx(*this, space, objective, state, o_.particles);
    auto& [summary, eval, n, count, rng] = ctx;

    if (state.weights.size() != count) {   // the first frame: a cloud around the initial pose, at rest
      state.particles.resize(count * n);
      for (std::size_t i = 0; i < state.particles.size(); ++i)
        state.particles[i] = state.estimate[i % n] + o_.init_noise_steps * space.step[i % n] * rng.normal();
      space.clamp(state.particles);
      state.particles_previous = state.particles;
      state.weights.assign(count, 1.0 / static_cast<double>(count));
    }
    const std::vector<int> pick = systematic_resample(state.weights, o_.particles, rng);
    std::vector<double> current(count * n), previous(count * n), moved(count * n);
    for (std::size_t i = 0; i < count; ++i)
      for (std::size_t d = 0; d < n; ++d) {
        const std::size_t src = static_cast<std::size_t>(pick[i]) * n + d;
        current[i * n + d] = state.particles[src];
        previous[i * n + d] = state.particles_previous[src];
      }
    prior_->sample(space, current, previous, o_.noise, rng, moved);
    const std::vector<double> scores = eval(moved);
    std::vector<double> weights = weights_for(scores, 1.0 / o_.temperature);

    const int best = argmax(scores);
    std::vector<double> result = row(moved, static_cast<std::size_t>(best), n);
    double score = scores[static_cast<std::size_t>(best)];
    if (o_.estimate_mean) {
      result = weighted_mean(moved, weights, space.dims);
      space.clamp(result);
      score = eval(result).front();
    }
    summary.details = {{"survival", survival_rate(weights)}, {"best_particle", scores[static_cast<std::size_t>(best)]},
                       {"prior", prior_->name()}};
    eval.finish(score, o_.estimate_mean ? "one generation; estimate = weighted mean" : "one generation; estimate = best particle");
    state.particles_previous = std::move(current);
    advance(state, std::move(moved), std::move(weights), result, score);
    return summary;
  }
};

}  // namespace

std::unique_ptr<Optimizer> make_condensation(const CondensationOptions& options, std::shared_ptr<const MotionPrior> prior) {
  return std::make_unique<Condensation>("condensation", options, std::move(prior));
}

}  // namespace hypotrack
