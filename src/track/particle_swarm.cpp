// Particle swarm optimisation with Clerc's constriction factor, as in FORTH's trackers: the swarm
// starts around the motion prior's prediction, each generation one batch of all particles.
#include <algorithm>
#include <cmath>
#include <fmt/format.h>

#include "search_common.hpp"

namespace hypotrack {
namespace {

using namespace track_detail;

class Swarm final : public OptimizerWith<SwarmOptions> {
public:
  using OptimizerWith::OptimizerWith;

  OptimizerSummary step(const SearchSpace& space, const BatchObjective& objective, TrackState& state) override {
    StepContext ctx(*this, space, objective, state, o_.particles);
    auto& [summary, eval, n, count, rng] = ctx;

    const std::vector<double> predicted = predict(space, state);
    // Particle 0 is the prediction itself, so the swarm never ends below it.
    std::vector<double> x(count * n), v(count * n, 0.0);
    for (std::size_t i = 0; i < x.size(); ++i)
      x[i] = predicted[i % n] + (i < n ? 0.0 : (2.0 * rng.uniform() - 1.0) * o_.init_spread_steps * space.step[i % n]);
    space.clamp(x);
    std::vector<double> f = eval(x);
    summary.initial_score = f[0];
    std::vector<double> pbest = x, pscore = f;
    int g = argmax(f);
    const double phi = o_.cognitive + o_.social;
    const double chi = 2.0 / std::abs(2.0 - phi - std::sqrt(phi * phi - 4.0 * phi));
    for (int gen = 1; gen < o_.generations; ++gen) {
      const std::size_t gb = static_cast<std::size_t>(g) * n;
      for (std::size_t i = 0; i < x.size(); ++i) {
        const double r1 = rng.uniform(), r2 = rng.uniform();
        v[i] = chi * (v[i] + o_.cognitive * r1 * (pbest[i] - x[i]) + o_.social * r2 * (pbest[gb + i % n] - x[i]));
        const double moved = space.clamped(i % n, x[i] + v[i]);
        if (moved != x[i] + v[i]) v[i] = 0.0;   // stopped at a limit
        x[i] = moved;
      }
      f = eval(x);
      for (std::size_t p = 0; p < count; ++p)
        if (f[p] > pscore[p]) {
          pscore[p] = f[p];
          std::copy_n(x.begin() + static_cast<std::ptrdiff_t>(p * n), n, pbest.begin() + static_cast<std::ptrdiff_t>(p * n));
        }
      g = argmax(pscore);
    }
    const std::vector<double> result = row(pbest, static_cast<std::size_t>(g), n);
    const double score = pscore[static_cast<std::size_t>(g)];
    summary.details = {{"constriction", chi}};
    eval.finish(score, fmt::format("{} generations", o_.generations));
    advance(state, result, score);
    return summary;
  }
};

}  // namespace

std::unique_ptr<Optimizer> make_swarm(const SwarmOptions& options, std::shared_ptr<const MotionPrior> prior) {
  return std::make_unique<Swarm>("pso", options, std::move(prior));
}

}  // namespace hypotrack
