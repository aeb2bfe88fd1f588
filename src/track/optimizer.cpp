// The Optimizer interface's shared parts: summaries, the state as JSON, options from JSON, make_optimizer.
#include "hypotrack/track/optimizer.hpp"

#include <array>
#include <cmath>
#include <fmt/format.h>
#include <cstdint>
#include <limits>
#include <set>
#include <type_traits>

#include "hypotrack/util/error.hpp"
#include "hypotrack/util/limits.hpp"

namespace hypotrack {
namespace {

using nlohmann::json;

[[noreturn]] void bad(std::string_view owner, std::string_view field, std::string_view why) {
  throw Error(fmt::format("{} options: {} {}", owner, field, why));
}

// At most `limit` (docs/limits.md): a count beyond it cannot fit in memory or never finishes.
void at_most(std::string_view owner, std::string_view field, long long v, long long limit) {
  if (v > limit) bad(owner, field, fmt::format("= {} is more than the limit of {} (docs/limits.md)", v, limit));
}

void positive(std::string_view owner, std::string_view field, double v) {
  if (!(v > 0.0) || !std::isfinite(v)) bad(owner, field, fmt::format("= {} must be positive", v));
}

// Reads the fields a JSON object names into an Options struct (null: all defaults); unknown keys
// and wrong types throw Error naming the key.
class OptionReader {
public:
  OptionReader(const json& j, std::string_view owner) : j_(j.is_null() ? empty() : j), owner_(owner) {
    if (!j_.is_object()) bad(owner, "(the options)", "must be a JSON object");
  }
  template <class T>
  OptionReader& field(const char* key, T& value) {
    known_.insert(key);
    if (const auto it = j_.find(key); it != j_.end()) {
      // A count must be a JSON integer that fits (3e9 would wrap, 1e30 is undefined).
      if constexpr (std::is_integral_v<T> && !std::is_same_v<T, bool>) {
        if (it->is_number_float()) bad(owner_, key, fmt::format("= {} must be a whole number", it->dump()));
        if (it->is_number_unsigned() ? it->template get<std::uint64_t>() > static_cast<std::uint64_t>(std::numeric_limits<T>::max())
                                     : it->is_number_integer() && (it->template get<std::int64_t>() < std::numeric_limits<T>::min() ||
                                                                   it->template get<std::int64_t>() > std::numeric_limits<T>::max()))
          bad(owner_, key, fmt::format("= {} is out of range", it->dump()));
      }
      try {
        value = it->template get<T>();
      } catch (const json::exception&) {
        bad(owner_, key, fmt::format("has the wrong type ({})", it->type_name()));
      }
    }
    return *this;
  }
  void finish() const {
    for (const auto& [key, value] : j_.items())
      if (!known_.contains(key)) bad(owner_, key, "is not an option");
  }

private:
  static const json& empty() {
    static const json e = json::object();
    return e;
  }
  const json& j_;
  std::string_view owner_;
  std::set<std::string, std::less<>> known_;
};

template <class T>
std::vector<T> vector_at(const json& j, const char* key) {
  const auto it = j.find(key);
  if (it == j.end()) throw Error(fmt::format("track state: missing key '{}'", key));
  try {
    return it->get<std::vector<T>>();
  } catch (const json::exception&) {
    throw Error(fmt::format("track state: '{}' must be an array of numbers", key));
  }
}

}  // namespace

std::string OptimizerSummary::brief() const {
  return fmt::format("{}: best {:.6g} after {} hypotheses in {} batches ({:.1f} ms objective, {:.1f} ms host): {}", optimizer,
                     best_score, evaluations, batches, objective_ms, host_ms, termination);
}

std::string OptimizerSummary::full_report() const {
  std::string s = fmt::format("optimizer      {}\nevaluations    {}\nbatches        {}\nobjective ms   {:.3f}\nhost ms        {:.3f}\n"
                              "initial score  {:.9g}\nbest score     {:.9g}\ntermination    {}\n",
                              optimizer, evaluations, batches, objective_ms, host_ms, initial_score, best_score, termination);
  if (!details.empty()) s += "details        " + details.dump() + "\n";
  return s;
}

nlohmann::json OptimizerSummary::to_json() const {
  auto number = [](double x) { return std::isfinite(x) ? json(x) : json(nullptr); };
  return {{"optimizer", optimizer},         {"evaluations", evaluations},         {"batches", batches},
          {"objective_ms", objective_ms},   {"host_ms", host_ms},                 {"best_score", number(best_score)},
          {"initial_score", number(initial_score)}, {"termination", termination}, {"details", details}};
}

nlohmann::json TrackState::to_json() const {
  return {{"frame", frame},         {"estimate", estimate},   {"previous", previous},
          {"score", std::isfinite(score) ? json(score) : json(nullptr)},
          {"particles", particles}, {"particles_previous", particles_previous},
          {"weights", weights},     {"rng", rng.state()}};
}

TrackState TrackState::from_json(const nlohmann::json& j) {
  if (!j.is_object()) throw Error("track state: must be a JSON object");
  TrackState s;
  if (!j.contains("frame") || !j["frame"].is_number_integer()) throw Error("track state: 'frame' must be an integer");
  s.frame = j["frame"].get<int>();
  s.estimate = vector_at<double>(j, "estimate");
  s.previous = vector_at<double>(j, "previous");
  if (!j.contains("score")) throw Error("track state: missing key 'score'");
  s.score = j["score"].is_number() ? j["score"].get<double>() : -INFINITY;
  s.particles = vector_at<double>(j, "particles");
  s.particles_previous = vector_at<double>(j, "particles_previous");
  s.weights = vector_at<double>(j, "weights");
  if (!j.contains("rng") || !j["rng"].is_string()) throw Error("track state: 'rng' must be a string");
  s.rng = Rng::from_state(j["rng"].get<std::string>());
  return s;
}

TrackState initial_track_state(std::span<const double> pose, std::uint64_t seed) {
  TrackState s;
  s.estimate.assign(pose.begin(), pose.end());
  s.previous = s.estimate;
  s.rng = Rng(seed);
  return s;
}

void CoarseToFineOptions::validate() const {
  constexpr std::string_view o = "c2f";
  if (samples_per_dof < 1) bad(o, "samples_per_dof", "must be at least 1");
  at_most(o, "samples_per_dof", samples_per_dof, kMaxHypotheses);
  positive(o, "spacing", spacing);
  if (beam < 1) bad(o, "beam", "must be at least 1");
  at_most(o, "beam", beam, kMaxHypotheses);
  if (gradient_iterations < 0) bad(o, "gradient_iterations", "must not be negative");
  at_most(o, "gradient_iterations", gradient_iterations, kMaxIterations);
  positive(o, "difference_step", difference_step);
  if (line_search.empty()) bad(o, "line_search", "must list at least one step");
  for (double a : line_search) positive(o, "line_search", a);
  if (!(tolerance >= 0.0)) bad(o, "tolerance", "must not be negative");
  if (!(damping >= 0.0 && damping <= 1.0)) bad(o, "damping", fmt::format("= {} must be in [0, 1]", damping));
  if (passes < 1) bad(o, "passes", "must be at least 1");
  at_most(o, "passes", passes, kMaxIterations);
  if (cma_generations < 0) bad(o, "cma_generations", "must not be negative");
  at_most(o, "cma_generations", cma_generations, kMaxIterations);
  if (cma_population < 4) bad(o, "cma_population", "must be at least 4");
  at_most(o, "cma_population", cma_population, kMaxHypotheses);
  positive(o, "cma_sigma", cma_sigma);
  if (cma_coarse_generations < 0 || cma_coarse_generations > cma_generations)
    bad(o, "cma_coarse_generations", "must be within 0..cma_generations");
}

void AnnealedOptions::validate() const {
  constexpr std::string_view o = "apf";
  if (particles < 2) bad(o, "particles", "must be at least 2");
  at_most(o, "particles", particles, kMaxHypotheses);
  if (layers < 1) bad(o, "layers", "must be at least 1");
  at_most(o, "layers", layers, kMaxIterations);
  if (!(survival > 0.0 && survival < 1.0)) bad(o, "survival", fmt::format("= {} must be in (0, 1)", survival));
  positive(o, "noise_steps", noise_steps);
  if (!(noise_shrink > 0.0 && noise_shrink <= 1.0)) bad(o, "noise_shrink", fmt::format("= {} must be in (0, 1]", noise_shrink));
}

void CondensationOptions::validate() const {
  constexpr std::string_view o = "condensation";
  if (particles < 2) bad(o, "particles", "must be at least 2");
  at_most(o, "particles", particles, kMaxHypotheses);
  positive(o, "init_noise_steps", init_noise_steps);
  if (!(noise >= 0.0) || !std::isfinite(noise)) bad(o, "noise", "must be finite and not negative");
  positive(o, "temperature", temperature);
}

void SwarmOptions::validate() const {
  constexpr std::string_view o = "pso";
  if (particles < 2) bad(o, "particles", "must be at least 2");
  at_most(o, "particles", particles, kMaxHypotheses);
  if (generations < 1) bad(o, "generations", "must be at least 1");
  at_most(o, "generations", generations, kMaxIterations);
  positive(o, "cognitive", cognitive);
  positive(o, "social", social);
  if (!(cognitive + social > 4.0)) bad(o, "cognitive + social", "must exceed 4 for the constriction factor");
  positive(o, "init_spread_steps", init_spread_steps);
}

std::span<const std::string_view> optimizer_names() {
  static constexpr std::array<std::string_view, 4> names{"c2f", "apf", "condensation", "pso"};
  return names;
}

std::unique_ptr<Optimizer> make_optimizer(std::string_view name, const nlohmann::json& options,
                                          std::shared_ptr<const MotionPrior> prior) {
  if (name == "c2f") {
    CoarseToFineOptions o;
    OptionReader(options, name)
        .field("samples_per_dof", o.samples_per_dof)
        .field("spacing", o.spacing)
        .field("beam", o.beam)
        .field("gradient_iterations", o.gradient_iterations)
        .field("difference_step", o.difference_step)
        .field("line_search", o.line_search)
        .field("tolerance", o.tolerance)
        .field("probe_moves", o.probe_moves)
        .field("seed_previous", o.seed_previous)
        .field("damping", o.damping)
        .field("passes", o.passes)
        .field("cma_generations", o.cma_generations)
        .field("cma_population", o.cma_population)
        .field("cma_sigma", o.cma_sigma)
        .field("cma_coarse_generations", o.cma_coarse_generations)
        .finish();
    // Options given without a coarse share keep the default's (60 of 80): {"cma_generations": 8}
    // scores 6 coarse, not an error for exceeding 8.
    if (options.contains("cma_generations") && !options.contains("cma_coarse_generations")) {
      const CoarseToFineOptions d;
      o.cma_coarse_generations = d.cma_generations == 0 ? 0 : o.cma_generations * d.cma_coarse_generations / d.cma_generations;
    }
    o.validate();
    if (!prior) prior = make_constant_velocity_prior({.damping = o.damping});
    return make_coarse_to_fine(o, std::move(prior));
  }
  // Condensation's particles carry their own velocity, last frame's noise included; undamped it
  // accumulates (docs/tracking.md), so its default prior halves it.
  if (!prior) prior = make_constant_velocity_prior({.damping = name == "condensation" ? 0.5 : 1.0});
  if (name == "apf") {
    AnnealedOptions o;
    OptionReader(options, name)
        .field("particles", o.particles)
        .field("layers", o.layers)
        .field("survival", o.survival)
        .field("noise_steps", o.noise_steps)
        .field("noise_shrink", o.noise_shrink)
        .finish();
    return make_annealed(o, std::move(prior));
  }
  if (name == "condensation") {
    CondensationOptions o;
    OptionReader(options, name)
        .field("particles", o.particles)
        .field("init_noise_steps", o.init_noise_steps)
        .field("noise", o.noise)
        .field("temperature", o.temperature)
        .field("estimate_mean", o.estimate_mean)
        .finish();
    return make_condensation(o, std::move(prior));
  }
  if (name == "pso") {
    SwarmOptions o;
    OptionReader(options, name)
        .field("particles", o.particles)
        .field("generations", o.generations)
        .field("cognitive", o.cognitive)
        .field("social", o.social)
        .field("init_spread_steps", o.init_spread_steps)
        .finish();
    return make_swarm(o, std::move(prior));
  }
  throw Error(fmt::format("unknown optimizer '{}' (choose c2f, apf, condensation or pso)", name));
}

}  // namespace hypotrack
