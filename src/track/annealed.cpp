// Deutscher's annealed particle filter (as in PARSEC bodytrack): per layer, one batch of all
// particles, a beta chosen so that about `survival` of them survive, resampling and diffusion
// whose noise shrinks layer by layer.
#include <algorithm>
#include <cmath>
#include <fmt/format.h>

#include "search_common.hpp"

namespace hypotrack {
namespace {

using namespace track_detail;

class Annealed final : public OptimizerWith<AnnealedOptions> {
public:
  using OptimizerWith::OptimizerWith;

  OptimizerSummary step(const SearchSpace& space, const BatchObjective& objective, TrackState& state) override {
    StepContext ctx(*this, space, objective, state, o_.particles);
    auto& [summary, eval, n, count, rng] = ctx;

    // The first layer: last frame's set resampled and moved by the estimate's predicted motion,
    // or (at the start, or when the set's size changed) copies of the prediction.
    const std::vector<double> predicted = predict(space, state);
    std::vector<double> particles(count * n);
    const bool carried = state.weights.size() == count;
    const std::vector<int> from = carried ? systematic_resample(state.weights, o_.particles, rng) : std::vector<int>{};
    for (std::size_t i = 0; i < count; ++i)
      for (std::size_t d = 0; d < n; ++d)
        particles[i * n + d] = carried ? state.particles[static_cast<std::size_t>(from[i]) * n + d] + predicted[d] - state.estimate[d]
                                       : predicted[d];
    double noise = o_.noise_steps;
    std::vector<double> weights, scores;
    nlohmann::json layers = nlohmann::json::array();
    for (int layer = 0; layer < o_.layers; ++layer) {
      if (layer > 0) {
        const std::vector<int> pick = systematic_resample(weights, o_.particles, rng);
        std::vector<double> next(count * n);
        for (std::size_t i = 0; i < count; ++i)
          std::copy_n(particles.begin() + static_cast<std::ptrdiff_t>(static_cast<std::size_t>(pick[i]) * n), n,
                      next.begin() + static_cast<std::ptrdiff_t>(i * n));
        particles = std::move(next);
        noise *= o_.noise_shrink;
      }
      for (std::size_t i = 0; i < particles.size(); ++i) particles[i] += noise * space.step[i % n] * rng.normal();
      space.clamp(particles);
      scores = eval(particles);
      const double beta = beta_for_survival(scores, o_.survival);
      weights = weights_for(scores, beta);
      layers.push_back({{"beta", beta}, {"survival", survival_rate(weights)}, {"best", scores[static_cast<std::size_t>(argmax(scores))]}, {"noise_steps", noise}});
    }
    // Deutscher's estimate is the weighted mean of the last layer; scored on its own, and the
    // best particle kept instead when the mean falls between modes.
    std::vector<double> mean = weighted_mean(particles, weights, space.dims);
    space.clamp(mean);
    const double mean_score = eval(mean).front();
    const int best = argmax(scores);
    const bool use_mean = mean_score >= scores[static_cast<std::size_t>(best)];
    std::vector<double> result = use_mean ? mean : row(particles, static_cast<std::size_t>(best), n);
    const double score = use_mean ? mean_score : scores[static_cast<std::size_t>(best)];
    summary.details = {{"layers", layers}, {"estimate", use_mean ? "weighted mean" : "best particle"}};
    eval.finish(score, fmt::format("{} annealing layers", o_.layers));
    state.particles_previous = particles;
    advance(state, std::move(particles), std::move(weights), result, score);
    return summary;
  }
};

}  // namespace

std::unique_ptr<Optimizer> make_annealed(const AnnealedOptions& options, std::shared_ptr<const MotionPrior> prior) {
  return std::make_unique<Annealed>("apf", options, std::move(prior));
}

}  // namespace hypotrack
