#pragma once
// Hansen's (mu/mu_w, lambda)-CMA-ES as a local search from a given pose: it learns the
// covariance of the moves that pay, so it can follow the narrow, coupled valleys (the pelvis
// forward with the torso's tilt and both hips) that one-DOF-at-a-time steps and steepest ascent
// cross only in zig-zags. Works in step units (x / step), so one sigma means the same motion
// for every DOF.
#include <span>
#include <vector>

#include "search_common.hpp"

namespace hypotrack::track_detail {

// The caller's options (defaults: CoarseToFineOptions's cma_* fields).
struct CmaSettings {
  int generations;         // batches; 0 returns the start
  int population;          // lambda: hypotheses per generation (one batch)
  double sigma;            // initial spread, in steps
  int coarse_generations = 0;   // the first ones score with the coarse evaluator
};

struct CmaResult {
  std::vector<double> x;   // the best pose evaluated (the start when nothing beat it)
  double score;
  double start_score;      // the start's score on the objective `score` is on (rescored after coarse generations)
  int generations;         // run
  double final_sigma;      // in steps
};

// From `start` (already scored: `start_score`); every generation is one batch of `population`.
// With `coarse`, the first settings.coarse_generations score with it; the start and the best so
// far are then rescored with `eval` before the rest (start_score is `coarse`'s then).
CmaResult cma_search(const SearchSpace& space, Evaluator& eval, std::span<const double> start, double start_score,
                     const CmaSettings& settings, Rng& rng, Evaluator* coarse = nullptr);

}  // namespace hypotrack::track_detail
