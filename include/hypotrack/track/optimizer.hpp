#pragma once
// The search layer's one interface: optimisers over a batched objective. Every
// optimiser hands a whole step (a sampling level, a gradient, an annealing layer, a swarm
// generation, a particle set) to the objective as ONE call, never one hypothesis at a time.
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "hypotrack/track/motion_prior.hpp"
#include "hypotrack/track/rng.hpp"
#include "hypotrack/track/search_space.hpp"

namespace hypotrack {

// n parameter vectors (n × dims, row-major) in, n log-likelihoods out (larger is better).
using BatchObjective = std::function<void(std::span<const double> params, std::span<double> log_likelihood)>;

// Ceres-style report of one optimiser step (one frame).
struct OptimizerSummary {
  std::string optimizer;
  long long evaluations = 0;     // hypotheses scored
  int batches = 0;               // objective calls
  double objective_ms = 0.0;     // wall time inside the objective
  double host_ms = 0.0;          // wall time of the optimiser's own work
  double best_score = 0.0;       // log-likelihood of the estimate
  double initial_score = 0.0;    // of the prediction it started from (NaN where not scored)
  std::string termination;       // why it stopped
  nlohmann::json details = nlohmann::json::object();   // optimiser-specific (levels, layers' betas, ...)

  std::string brief() const;        // one line
  std::string full_report() const;  // several lines
  nlohmann::json to_json() const;
};

// The optimisers' whole state between frames, as data (checkpoints, resume, determinism).
struct TrackState {
  int frame = 0;                          // frames stepped so far
  std::vector<double> estimate;           // dims: the latest estimate
  std::vector<double> previous;           // dims: the one before (equal to estimate at the start)
  double score = 0.0;                     // the estimate's log-likelihood (0 before the first step)
  std::vector<double> particles;          // n × dims: a particle filter's set (empty until used)
  std::vector<double> particles_previous; // n × dims: each particle one frame before
  std::vector<double> weights;            // n, summing to 1
  Rng rng;

  nlohmann::json to_json() const;         // doubles round-trip exactly
  // Throws Error naming the key for a malformed state.
  static TrackState from_json(const nlohmann::json& j);
};
// The state before the first frame: the initial pose (no velocity) and the seeded generator.
TrackState initial_track_state(std::span<const double> pose, std::uint64_t seed);

class Optimizer {
public:
  virtual ~Optimizer() = default;
  virtual std::string name() const = 0;
  // One frame: from state (estimate, velocity, particles) to the new estimate, which it stores
  // (previous ← estimate, estimate ← result, frame + 1). Throws Error for a state that does not
  // fit the space or a poses outside its limits.
  virtual OptimizerSummary step(const SearchSpace& space, const BatchObjective& objective, TrackState& state) = 0;
  // The same with a cheaper approximation of the objective (the likelihood at a smaller working
  // size) that an optimiser may use for its early, exploratory stages; the estimate and its score
  // still come from `objective`. c2f uses it (levels, gradient search, cma_coarse_generations);
  // the others ignore it.
  virtual OptimizerSummary step_with_coarse(const SearchSpace& space, const BatchObjective& objective,
                                            const BatchObjective& /*coarse*/, TrackState& state) {
    return step(space, objective, state);
  }
};

// Roberts §3.3: constant-velocity prediction, hierarchical grid sampling level by level, then a
// gradient search from the best samples.
struct CoarseToFineOptions {
  int samples_per_dof = 4;        // grid points per DOF of a level (4 for Roberts' 64 per upper arm)
  double spacing = 2.0;           // grid spacing in steps (two half limb widths)
  int beam = 3;                   // candidates kept per level; each seeds a gradient search
  int gradient_iterations = 10;   // at most, per seed
  double difference_step = 0.1;   // central-difference step, in steps
  std::vector<double> line_search = {2.0, 1.0, 0.5, 0.25, 0.125};  // largest DOF move per trial, in steps
  double tolerance = 1e-6;        // stop a seed when a step gains less log-likelihood than this
  bool probe_moves = true;        // a seed may move to its best central-difference probe
  bool seed_previous = false;     // the first level also searches around the last estimate (no velocity)
  double damping = 0.5;           // of the default constant-velocity prediction (ignored with a given prior)
  int passes = 2;                 // levels + gradient search, each pass around the last one's beam at half its spacing
  // A CMA-ES search from the best pose after the passes (0 generations: none); it moves coupled
  // DOFs together, which the levels and the steepest ascent do not.
  int cma_generations = 80;
  int cma_population = 96;        // hypotheses per generation (one batch)
  double cma_sigma = 0.1;         // initial spread, in steps
  // Of cma_generations, how many come first and score with the coarse objective (step_with_coarse;
  // ignored without one); the start and the best so far are then rescored with the fine one.
  // Options that set cma_generations alone keep this share of them (make_optimizer).
  int cma_coarse_generations = 60;
  void validate() const;
};

// Deutscher's annealed particle filter as in PARSEC bodytrack.
struct AnnealedOptions {
  int particles = 200;
  int layers = 5;
  double survival = 0.5;          // share of the particles surviving each layer (sets beta per layer)
  double noise_steps = 0.2;       // diffusion of the first layer, in steps (1 step tracked worse: docs/tracking.md)
  double noise_shrink = 0.6;      // each later layer's noise is this times the one before
  void validate() const;
};

// Condensation (Isard & Blake; Sidenbladh §5.3, Jaeggli §3): resample, propagate with the motion
// prior, weight by the likelihood.
struct CondensationOptions {
  int particles = 500;
  double init_noise_steps = 0.5;  // spread of the first frame's particles around the initial pose
  double noise = 1.0;             // scale on the prior's own noise
  double temperature = 1.0;       // weights ∝ exp(log_likelihood / temperature)
  bool estimate_mean = true;      // the estimate is the weighted mean (else the best particle)
  void validate() const;
};

// Particle swarm optimisation with Clerc's constriction, as in FORTH's hand and body trackers.
struct SwarmOptions {
  int particles = 64;
  int generations = 20;
  double cognitive = 2.8;         // c1
  double social = 1.3;            // c2 (c1 + c2 > 4 for the constriction factor)
  double init_spread_steps = 0.5; // particles start uniformly within ± this around the prediction (2 tracked worse)
  void validate() const;
};

std::unique_ptr<Optimizer> make_coarse_to_fine(const CoarseToFineOptions& options, std::shared_ptr<const MotionPrior> prior);
std::unique_ptr<Optimizer> make_annealed(const AnnealedOptions& options, std::shared_ptr<const MotionPrior> prior);
std::unique_ptr<Optimizer> make_condensation(const CondensationOptions& options, std::shared_ptr<const MotionPrior> prior);
std::unique_ptr<Optimizer> make_swarm(const SwarmOptions& options, std::shared_ptr<const MotionPrior> prior);

// By name (c2f | apf | condensation | pso), with the options as a JSON object of the Options
// fields (absent fields keep their defaults; an unknown field or wrong type throws Error naming
// it). A null prior means constant velocity with default options (damping 0.5 for condensation).
std::unique_ptr<Optimizer> make_optimizer(std::string_view name, const nlohmann::json& options = nlohmann::json::object(),
                                          std::shared_ptr<const MotionPrior> prior = nullptr);
std::span<const std::string_view> optimizer_names();

}  // namespace hypotrack
