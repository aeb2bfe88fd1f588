// Roberts §3.3: hierarchical grid sampling around the constant-velocity prediction, level by
// level down the kinematic tree, then a batched gradient search from the best samples; with
// `passes` > 1 both again around the result, at half the grid spacing each pass.
#include <algorithm>
#include <cmath>
#include <fmt/format.h>

#include "cma_es.hpp"
#include "search_common.hpp"
#include "hypotrack/util/error.hpp"
#include "hypotrack/util/limits.hpp"

namespace hypotrack {
namespace {

using track_detail::Evaluator;
using track_detail::OptimizerWith;
using track_detail::row;

struct Candidate {
  std::vector<double> x;
  double score;
};

// The best `k` distinct candidates, highest score first (ties: earlier first).
std::vector<Candidate> best_of(std::vector<Candidate> all, int k) {
  std::stable_sort(all.begin(), all.end(), [](const Candidate& a, const Candidate& b) { return a.score > b.score; });
  std::vector<Candidate> out;
  for (auto& c : all) {
    if (static_cast<int>(out.size()) == k) break;
    if (std::none_of(out.begin(), out.end(), [&](const Candidate& o) { return o.x == c.x; })) out.push_back(std::move(c));
  }
  return out;
}

class CoarseToFine final : public OptimizerWith<CoarseToFineOptions> {
public:
  using OptimizerWith::OptimizerWith;

  OptimizerSummary step(const SearchSpace& space, const BatchObjective& objective, TrackState& state) override {
    return step_with_coarse(space, objective, objective, state);
  }
  // The levels, the gradient search and the first cma_coarse_generations score with `coarse`;
  // the beam (or CMA-ES's start and best) is then rescored with `objective`, which the rest use.
  OptimizerSummary step_with_coarse(const SearchSpace& space, const BatchObjective& objective,
                                    const BatchObjective& coarse, TrackState& state) override {
    OptimizerSummary summary = track_detail::begin_step(*this, space, state);
    Evaluator eval(objective, space.dims, summary);
    Evaluator coarse_eval(coarse, space.dims, summary);   // the levels and gradient search: `objective` itself from step()
    const bool two_levels = &coarse != &objective;
    const auto n = static_cast<std::size_t>(space.dims);

    const std::vector<double> predicted = predict(space, state);
    std::vector<Candidate> beam{{predicted, -INFINITY}};
    // A wrong velocity (a noisy last estimate, a change of direction) sends the prediction away;
    // the last estimate itself is the no-velocity alternative.
    if (o_.seed_previous && state.estimate != predicted) beam.push_back({state.estimate, -INFINITY});
    nlohmann::json levels = nlohmann::json::array();
    bool first = true;
    int iterations = 0;
    std::string termination;
    double spacing = o_.spacing;
    for (int pass = 0; pass < o_.passes; ++pass, spacing *= 0.5) {
      for (const auto& level : space.levels) {
        // Every beam candidate with every grid offset of this level's DOFs, in one batch; the
        // first batch also scores the prediction itself.
        const double hypotheses = std::pow(o_.samples_per_dof, static_cast<double>(level.size())) * static_cast<double>(beam.size());
        if (hypotheses > kMaxHypotheses)
          throw Error(fmt::format("c2f options: samples_per_dof {} over a level of {} DOFs for {} beam candidates is {:.0f} "
                                  "hypotheses a batch, more than the limit of {} (docs/limits.md)",
                                  o_.samples_per_dof, level.size(), beam.size(), hypotheses, kMaxHypotheses));
        const std::size_t grid = static_cast<std::size_t>(std::pow(o_.samples_per_dof, static_cast<double>(level.size())));
        std::vector<double> batch;
        if (first) batch = predicted;
        for (const Candidate& c : beam)
          for (std::size_t g = 0; g < grid; ++g) {
            std::vector<double> x = c.x;
            std::size_t code = g;
            for (int d : level) {
              const auto j = static_cast<double>(code % static_cast<std::size_t>(o_.samples_per_dof));
              code /= static_cast<std::size_t>(o_.samples_per_dof);
              x[static_cast<std::size_t>(d)] += (j - 0.5 * (o_.samples_per_dof - 1)) * spacing * space.step[static_cast<std::size_t>(d)];
            }
            batch.insert(batch.end(), x.begin(), x.end());
          }
        space.clamp(batch);
        const std::vector<double> scores = coarse_eval(batch);
        std::vector<Candidate> all = first ? std::vector<Candidate>{} : beam;
        for (std::size_t i = 0; i < scores.size(); ++i)
          all.push_back({row(batch, i, n), scores[i]});
        if (first) summary.initial_score = two_levels ? NAN : scores[0];   // the prediction's, on `objective` only
        first = false;
        beam = best_of(std::move(all), o_.beam);
        levels.push_back({{"dofs", level.size()}, {"samples", scores.size()}, {"best", beam.front().score}});
      }
      const auto [it, why] = gradient_search(space, coarse_eval, beam);
      iterations += it;
      termination = why;
    }
    // The beam rescored with the fine objective, unless CMA-ES starts with coarse generations.
    if (two_levels && !(o_.cma_generations > 0 && o_.cma_coarse_generations > 0)) {
      std::vector<double> batch;
      for (const Candidate& c : beam) batch.insert(batch.end(), c.x.begin(), c.x.end());
      const std::vector<double> scores = eval(batch);
      for (std::size_t i = 0; i < beam.size(); ++i) beam[i].score = scores[i];
    }
    Candidate best = best_of(beam, 1).front();
    summary.details = {{"levels", levels}, {"gradient_iterations", iterations}};
    if (o_.cma_generations > 0) {
      track_detail::CmaResult cma = track_detail::cma_search(
          space, eval, best.x, best.score,
          {o_.cma_generations, o_.cma_population, o_.cma_sigma, o_.cma_coarse_generations}, state.rng,
          two_levels ? &coarse_eval : nullptr);
      best = {std::move(cma.x), cma.score};
      summary.details["cma"] = {{"generations", cma.generations}, {"gain", best.score - cma.start_score}, {"final_sigma", cma.final_sigma}};
    }
    eval.finish(best.score, termination);
    track_detail::advance(state, best.x, best.score);
    return summary;
  }

private:
  // Steepest ascent in step-normalised coordinates for all seeds at once: one batch of central
  // differences (2 · dims per seed), one batch of line-search trials.
  std::pair<int, std::string> gradient_search(const SearchSpace& space, Evaluator& eval, std::vector<Candidate>& seeds) const {
    const auto n = static_cast<std::size_t>(space.dims);
    std::vector<bool> active(seeds.size(), true);
    for (int it = 0; it < o_.gradient_iterations; ++it) {
      std::vector<std::size_t> live;
      for (std::size_t s = 0; s < seeds.size(); ++s)
        if (active[s]) live.push_back(s);
      if (live.empty()) return {it, "converged: no line-search step gained more than the tolerance"};
      std::vector<double> probes;
      for (std::size_t s : live)
        for (std::size_t d = 0; d < n; ++d)
          for (double sign : {1.0, -1.0}) {
            std::vector<double> x = seeds[s].x;
            x[d] += sign * o_.difference_step * space.step[d];
            probes.insert(probes.end(), x.begin(), x.end());
          }
      space.clamp(probes);
      const std::vector<double> f = eval(probes);
      // The probes are samples too: a seed moves to its best probe when that beats the line search.
      std::vector<Candidate> best_probe;
      for (std::size_t i = 0; i < live.size() && o_.probe_moves; ++i) {
        const auto first = f.begin() + static_cast<std::ptrdiff_t>(i * 2 * n);
        const auto k = static_cast<std::size_t>(std::max_element(first, first + static_cast<std::ptrdiff_t>(2 * n)) - f.begin());
        best_probe.push_back({row(probes, k, n), f[k]});
      }
      std::vector<double> trials;
      std::vector<std::vector<double>> directions;
      for (std::size_t i = 0; i < live.size(); ++i) {
        std::vector<double> g(n, 0.0);   // gradient in step units
        double largest = 0.0;
        for (std::size_t d = 0; d < n; ++d) {
          const std::size_t plus = (i * n + d) * 2, minus = plus + 1;
          const double dx = probes[plus * n + d] - probes[minus * n + d];
          if (dx > 0.0 && std::isfinite(f[plus]) && std::isfinite(f[minus]))
            g[d] = (f[plus] - f[minus]) / dx * space.step[d];
          largest = std::max(largest, std::abs(g[d]));
        }
        std::vector<double> dir(n, 0.0);
        if (largest > 0.0)
          for (std::size_t d = 0; d < n; ++d) dir[d] = g[d] / largest * space.step[d];
        for (double a : o_.line_search) {
          std::vector<double> x = seeds[live[i]].x;
          for (std::size_t d = 0; d < n; ++d) x[d] += a * dir[d];
          trials.insert(trials.end(), x.begin(), x.end());
        }
        directions.push_back(std::move(dir));
      }
      space.clamp(trials);
      const std::vector<double> t = eval(trials);
      const std::size_t per = o_.line_search.size();
      for (std::size_t i = 0; i < live.size(); ++i) {
        const auto first = t.begin() + static_cast<std::ptrdiff_t>(i * per);
        const auto best = std::max_element(first, first + static_cast<std::ptrdiff_t>(per));
        Candidate& seed = seeds[live[i]];
        const double probe = o_.probe_moves ? best_probe[i].score : -INFINITY;
        if (std::max(*best, probe) > seed.score + o_.tolerance) {
          const auto k = static_cast<std::size_t>(best - t.begin());
          seed = *best >= probe ? Candidate{row(trials, k, n), *best} : std::move(best_probe[i]);
        } else {
          active[live[i]] = false;
        }
      }
    }
    const bool any = std::any_of(active.begin(), active.end(), [](bool a) { return a; });
    return {o_.gradient_iterations, any ? "gradient iteration limit" : "converged: no line-search step gained more than the tolerance"};
  }
};

}  // namespace

std::unique_ptr<Optimizer> make_coarse_to_fine(const CoarseToFineOptions& options, std::shared_ptr<const MotionPrior> prior) {
  return std::make_unique<CoarseToFine>("c2f", options, std::move(prior));
}

}  // namespace hypotrack
