// Every optimiser on an analytic batched objective in Roberts' 22-DOF space of the committed walk:
// it finds the peak from a perturbed start, stays inside the limits, hands each step over as one
// batch of the expected size, is deterministic for a seed and continues identically after a
// save and restore of its state.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>

#include "hypotrack/util/error.hpp"
#include "track/track_fixtures.hpp"

namespace hypotrack {
namespace {

using track_test::max_error_steps;
using track_test::PeakObjective;
using track_test::rms_error_steps;
using track_test::Walk;

class Optimizers : public ::testing::Test {
protected:
  void SetUp() override {
    objective.space = &walk.space;
    objective.optimum = walk.params(300);
    walk.space.clamp(objective.optimum);
    objective.decoy = objective.optimum;
    for (int d = 6; d < 22; d += 2) objective.decoy[static_cast<std::size_t>(d)] += 8.0 * walk.space.step[static_cast<std::size_t>(d)];
    // The start: 1.5 steps off in every DOF, signs alternating.
    start = objective.optimum;
    for (std::size_t d = 0; d < start.size(); ++d) start[d] += (d % 2 ? 1.5 : -1.5) * walk.space.step[d];
    walk.space.clamp(start);
  }
  // `frames` steps on the static peak from the perturbed start.
  TrackState run(Optimizer& opt, int frames, std::uint64_t seed = 7) const {
    TrackState state = initial_track_state(start, seed);
    for (int f = 0; f < frames; ++f) opt.step(walk.space, objective.objective(), state);
    return state;
  }
  Walk walk;
  PeakObjective objective;
  std::vector<double> start;
};

// Roberts' own coarse-to-fine search: one pass, a beam of 2, no CMA-ES stage (the tracker's
// defaults add a second pass, a wider beam and CMA-ES on top of it).
namespace {
const nlohmann::json k_roberts_c2f = {{"beam", 2}, {"passes", 1}, {"cma_generations", 0}, {"cma_coarse_generations", 0}};
nlohmann::json roberts_c2f(const nlohmann::json& overrides) {
  nlohmann::json options = k_roberts_c2f;
  options.update(overrides);
  return options;
}
}  // namespace

TEST_F(Optimizers, CoarseToFineFindsThePeakInOneFrameInRobertsBatches) {
  const auto opt = make_optimizer("c2f", k_roberts_c2f);
  TrackState state = initial_track_state(start, 1);
  const OptimizerSummary s = opt->step(walk.space, objective.objective(), state);
  std::cout << "c2f: max error " << max_error_steps(walk.space, state.estimate, objective.optimum) << " steps, "
            << s.evaluations << " hypotheses\n";
  EXPECT_LT(max_error_steps(walk.space, state.estimate, objective.optimum), 0.05) << s.full_report();
  EXPECT_EQ(state.frame, 1);
  EXPECT_EQ(state.previous, start);
  EXPECT_DOUBLE_EQ(s.best_score, objective.score(state.estimate));
  EXPECT_GT(s.best_score, s.initial_score);
  // Levels: the prediction plus 64 for the root translation, then beam (2) × 4^dofs per level;
  // then per gradient iteration 2 × 22 probes and 5 line-search trials per live seed.
  const std::vector<std::size_t> levels{65, 128, 128, 8, 128, 8, 128, 8, 128, 8};
  ASSERT_GT(objective.batch_sizes.size(), levels.size());
  EXPECT_EQ(std::vector<std::size_t>(objective.batch_sizes.begin(), objective.batch_sizes.begin() + 10), levels);
  for (std::size_t i = levels.size(); i + 1 < objective.batch_sizes.size(); i += 2) {
    const std::size_t seeds = objective.batch_sizes[i] / 44;
    EXPECT_EQ(objective.batch_sizes[i], seeds * 44);
    EXPECT_EQ(objective.batch_sizes[i + 1], seeds * 5);
  }
  EXPECT_EQ(s.batches, static_cast<int>(objective.batch_sizes.size()));
  EXPECT_TRUE(objective.all_inside);
}

TEST_F(Optimizers, CoarseToFineSecondPassSamplesTheLevelsAgainAroundTheResult) {
  // The decoy mixture, from a start 4 steps off in every DOF (signs alternating).
  for (std::size_t d = 0; d < start.size(); ++d) start[d] = objective.optimum[d] + (d % 2 ? 4.0 : -4.0) * walk.space.step[d];
  walk.space.clamp(start);
  TrackState one = initial_track_state(start, 1), two = one;
  const OptimizerSummary s1 = make_optimizer("c2f", k_roberts_c2f)->step(walk.space, objective.objective(), one);
  const std::vector<std::size_t> first_pass = objective.batch_sizes;
  objective.batch_sizes.clear();
  const OptimizerSummary s2 = make_optimizer("c2f", roberts_c2f({{"passes", 2}}))->step(walk.space, objective.objective(), two);
  std::cout << "c2f from 4 steps off: max error " << max_error_steps(walk.space, one.estimate, objective.optimum) << " steps in one pass ("
            << s1.evaluations << " hypotheses), " << max_error_steps(walk.space, two.estimate, objective.optimum) << " in two ("
            << s2.evaluations << ")\n";
  // The first pass is the one-pass search; the second starts with the levels again (no prediction).
  ASSERT_GT(objective.batch_sizes.size(), first_pass.size() + 10);
  EXPECT_EQ(std::vector<std::size_t>(objective.batch_sizes.begin(), objective.batch_sizes.begin() + static_cast<std::ptrdiff_t>(first_pass.size())),
            first_pass);
  const std::vector<std::size_t> levels{128, 128, 128, 8, 128, 8, 128, 8, 128, 8};
  EXPECT_EQ(std::vector<std::size_t>(objective.batch_sizes.begin() + static_cast<std::ptrdiff_t>(first_pass.size()),
                                     objective.batch_sizes.begin() + static_cast<std::ptrdiff_t>(first_pass.size() + 10)),
            levels);
  EXPECT_GE(s2.best_score, s1.best_score);
  EXPECT_LT(max_error_steps(walk.space, two.estimate, objective.optimum), 0.05) << s2.full_report();
  EXPECT_TRUE(objective.all_inside);
  EXPECT_THROW(make_optimizer("c2f", {{"passes", 0}}), Error);
}

// A narrow valley across two DOFs (the root's x translation against its first rotation, as a
// torso tilted about the chest is on the real likelihood), quantised like a likelihood of whole
// pixels. With the levels and the gradient search switched off (one sample per DOF, no
// iterations), the CMA-ES stage alone must learn the valley's direction and go down it.
TEST_F(Optimizers, CoarseToFineCmaStageFollowsACoupledValley) {
  const std::vector<double> optimum = objective.optimum;
  std::vector<std::size_t> sizes;
  const SearchSpace& space = walk.space;
  const auto valley = [&](std::span<const double> x) {
    double f = 0.0;
    std::vector<double> u(x.size());
    for (std::size_t d = 0; d < x.size(); ++d) u[d] = std::round(4.0 * (x[d] - optimum[d]) / space.step[d]) / 4.0;
    for (std::size_t d = 1; d < x.size(); ++d)
      if (d != 3) f += u[d] * u[d];
    return -(f + 1000.0 * std::pow(u[0] + u[3], 2) + std::pow(u[0] - u[3], 2));
  };
  const BatchObjective objective_fn = [&](std::span<const double> params, std::span<double> out) {
    sizes.push_back(out.size());
    for (std::size_t i = 0; i < out.size(); ++i) out[i] = valley(params.subspan(i * 22, 22));
  };
  std::vector<double> from = optimum;   // 2.3 steps along the valley, off the levels' grid
  from[0] += 2.3 * space.step[0];
  from[3] -= 2.3 * space.step[3];
  space.clamp(from);
  const nlohmann::json plain_options = roberts_c2f({{"samples_per_dof", 1}, {"gradient_iterations", 0}});
  TrackState plain = initial_track_state(from, 5), cma = plain, again = plain;
  make_optimizer("c2f", plain_options)->step(space, objective_fn, plain);
  sizes.clear();
  nlohmann::json cma_options = plain_options;
  cma_options.update({{"cma_generations", 40}, {"cma_population", 16}, {"cma_sigma", 0.5}});
  const OptimizerSummary s = make_optimizer("c2f", cma_options)->step(space, objective_fn, cma);
  make_optimizer("c2f", cma_options)->step(space, objective_fn, again);
  const double along_plain = std::abs((plain.estimate[0] - optimum[0]) / space.step[0] - (plain.estimate[3] - optimum[3]) / space.step[3]);
  const double along_cma = std::abs((cma.estimate[0] - optimum[0]) / space.step[0] - (cma.estimate[3] - optimum[3]) / space.step[3]);
  std::cout << "valley: start score " << valley(plain.estimate) << " (" << along_plain << " steps along), after CMA-ES "
            << valley(cma.estimate) << " (" << along_cma << ")\n";
  EXPECT_GT(valley(cma.estimate), valley(plain.estimate));
  EXPECT_LT(along_cma, 0.5 * along_plain);
  // The last 40 batches are the generations, 16 hypotheses each; the report says what it gained.
  ASSERT_GE(sizes.size(), 40u);
  EXPECT_EQ(std::vector<std::size_t>(sizes.end() - 40, sizes.end()), std::vector<std::size_t>(40, 16));
  EXPECT_GT(s.details.at("cma").at("gain").get<double>(), 0.0);
  EXPECT_DOUBLE_EQ(s.best_score, valley(cma.estimate));
  EXPECT_EQ(again.estimate, cma.estimate);   // the state's generator: deterministic for a seed
  EXPECT_THROW(make_optimizer("c2f", {{"cma_population", 2}}), Error);
  EXPECT_THROW(make_optimizer("c2f", {{"cma_sigma", 0.0}}), Error);
}

// step_with_coarse: the levels, the gradient search and the first cma_coarse_generations go to
// the coarse objective (here the same peak, moved by half a step in every DOF, as a smaller
// working size moves it), the rest of the CMA-ES and the final score to the fine one.
TEST_F(Optimizers, CoarseToFineScoresItsEarlyStagesWithTheCoarseObjective) {
  PeakObjective coarse = objective;
  for (std::size_t d = 0; d < coarse.optimum.size(); ++d) coarse.optimum[d] += 0.5 * walk.space.step[d];
  walk.space.clamp(coarse.optimum);
  coarse.decoy = coarse.optimum;
  const nlohmann::json options = roberts_c2f({{"cma_generations", 10}, {"cma_population", 16}, {"cma_coarse_generations", 6}});
  TrackState state = initial_track_state(start, 3);
  const OptimizerSummary s =
      make_optimizer("c2f", options)->step_with_coarse(walk.space, objective.objective(), coarse.objective(), state);
  // Fine: the switch's rescoring of the CMA-ES start and best so far, then the last 4 generations.
  EXPECT_EQ(objective.batch_sizes, (std::vector<std::size_t>{2, 16, 16, 16, 16}));
  // Coarse: the 10 levels first (as on the fine objective alone), the CMA-ES's first 6 generations last.
  ASSERT_GT(coarse.batch_sizes.size(), 16u);
  EXPECT_EQ(coarse.batch_sizes.front(), 65u);
  EXPECT_EQ(std::vector<std::size_t>(coarse.batch_sizes.end() - 6, coarse.batch_sizes.end()), std::vector<std::size_t>(6, 16));
  EXPECT_EQ(s.batches, static_cast<int>(objective.batch_sizes.size() + coarse.batch_sizes.size()));
  EXPECT_DOUBLE_EQ(s.best_score, objective.score(state.estimate));   // the estimate's fine score
  // Scores of one objective only: no initial score (the prediction was scored coarse), and the
  // CMA-ES gain against its start's fine score (never negative: the best is at least the start).
  EXPECT_TRUE(std::isnan(s.initial_score));
  EXPECT_GE(s.details.at("cma").at("gain").get<double>(), 0.0);
  EXPECT_LT(max_error_steps(walk.space, state.estimate, objective.optimum), 1.0) << s.full_report();

  // Without coarse CMA-ES generations, the beam is rescored once and CMA-ES runs on the fine objective.
  objective.batch_sizes.clear();
  TrackState plain = initial_track_state(start, 3);
  make_optimizer("c2f", roberts_c2f({{"cma_generations", 3}, {"cma_population", 16}}))
      ->step_with_coarse(walk.space, objective.objective(), coarse.objective(), plain);
  EXPECT_EQ(objective.batch_sizes, (std::vector<std::size_t>{2, 16, 16, 16}));   // beam 2, then 3 generations

  // Every other optimiser ignores the coarse objective.
  objective.batch_sizes.clear();
  coarse.batch_sizes.clear();
  TrackState pso = initial_track_state(start, 3);
  make_optimizer("pso")->step_with_coarse(walk.space, objective.objective(), coarse.objective(), pso);
  EXPECT_TRUE(coarse.batch_sizes.empty());
  EXPECT_FALSE(objective.batch_sizes.empty());
  EXPECT_THAT([] { make_optimizer("c2f", {{"cma_generations", 4}, {"cma_coarse_generations", 5}}); },
              ::testing::ThrowsMessage<Error>(::testing::HasSubstr("cma_coarse_generations")));
}

TEST_F(Optimizers, AnnealedParticleFilterFindsThePeak) {
  // A wide first layer (1 step, wider than the default): 1000 hypotheses per frame in 22
  // DOFs land within a step of the peak (RMS) from 1.5 steps off in the first frame, and stay.
  {
    const auto opt = make_optimizer("apf", {{"noise_steps", 1.0}});
    TrackState state = initial_track_state(start, 3);
    for (int f = 0; f < 3; ++f) {
      objective.batch_sizes.clear();
      const OptimizerSummary s = opt->step(walk.space, objective.objective(), state);
      EXPECT_EQ(objective.batch_sizes, (std::vector<std::size_t>{200, 200, 200, 200, 200, 1})) << s.full_report();
      const double error = rms_error_steps(walk.space, state.estimate, objective.optimum);
      std::cout << "apf (noise_steps 1) frame " << f << ": RMS error " << error << " steps\n";
      EXPECT_LT(error, 1.0);
    }
    EXPECT_EQ(state.weights.size(), 200u);
  }
  // The default first layer (0.2 steps) is for tracking from a known pose, where a frame moves
  // little: from 1.5 steps off it closes in over frames and is within a step from the third on.
  const auto opt = make_optimizer("apf");
  TrackState state = initial_track_state(start, 3);
  double last = rms_error_steps(walk.space, state.estimate, objective.optimum);
  for (int f = 0; f < 5; ++f) {
    opt->step(walk.space, objective.objective(), state);
    const double error = rms_error_steps(walk.space, state.estimate, objective.optimum);
    std::cout << "apf (defaults) frame " << f << ": RMS error " << error << " steps\n";
    if (f < 2) {
      EXPECT_LT(error, last);
    } else {
      EXPECT_LT(error, 1.0);
    }
    last = error;
  }
  EXPECT_TRUE(objective.all_inside);
}

TEST_F(Optimizers, CondensationFindsThePeak) {
  const auto opt = make_optimizer("condensation");
  TrackState state = initial_track_state(start, 5);
  for (int f = 0; f < 10; ++f) {
    objective.batch_sizes.clear();
    opt->step(walk.space, objective.objective(), state);
    EXPECT_EQ(objective.batch_sizes, (std::vector<std::size_t>{500, 1}));
  }
  const double error = rms_error_steps(walk.space, state.estimate, objective.optimum);
  std::cout << "condensation after 10 frames: RMS error " << error << " steps\n";
  EXPECT_LT(error, 0.7);
  EXPECT_TRUE(objective.all_inside);
}

TEST_F(Optimizers, CondensationDriftsWithAnUndampedPrior) {
  // Why condensation's default prior is damped: each particle's velocity holds its last draw's
  // noise, and at damping 1 that noise accumulates frame after frame.
  double error[2] = {};
  for (int k = 0; k < 2; ++k) {
    const auto opt = make_optimizer("condensation", {}, make_constant_velocity_prior({.damping = k == 0 ? 0.5 : 1.0}));
    const TrackState state = run(*opt, 12, 5);
    error[k] = rms_error_steps(walk.space, state.estimate, objective.optimum);
  }
  std::cout << "condensation after 12 frames: RMS error " << error[0] << " steps at damping 0.5, " << error[1]
            << " at damping 1\n";
  EXPECT_LT(2.0 * error[0], error[1]);
}

TEST_F(Optimizers, ParticleSwarmFindsThePeak) {
  const auto opt = make_optimizer("pso", {{"generations", 40}});
  TrackState state = initial_track_state(start, 9);
  const OptimizerSummary s = opt->step(walk.space, objective.objective(), state);
  EXPECT_EQ(objective.batch_sizes, std::vector<std::size_t>(40, 64));
  std::cout << "pso: max error " << max_error_steps(walk.space, state.estimate, objective.optimum) << " steps\n";
  EXPECT_LT(max_error_steps(walk.space, state.estimate, objective.optimum), 0.5) << s.full_report();
  EXPECT_GE(s.best_score, s.initial_score);
  EXPECT_TRUE(objective.all_inside);
}

TEST_F(Optimizers, LimitsHoldWhenThePeakLiesBeyondThem) {
  // The knee's peak 20 degrees past its upper limit: every hypothesis stays inside and the
  // estimate sits on the limit.
  objective.optimum[17] = walk.space.upper[17] + 20.0;
  for (const auto name : optimizer_names()) {
    SCOPED_TRACE(name);
    objective.all_inside = true;
    const auto opt = make_optimizer(name);
    const TrackState state = run(*opt, 2);
    EXPECT_TRUE(objective.all_inside);
    EXPECT_TRUE(walk.space.inside(state.estimate));
    if (name == "c2f") {
      EXPECT_EQ(state.estimate[17], walk.space.upper[17]);
    }
  }
}

TEST_F(Optimizers, DeterministicForASeedAndResumableFromSavedState) {
  for (const auto name : optimizer_names()) {
    SCOPED_TRACE(name);
    const auto opt = make_optimizer(name, name == "c2f" ? nlohmann::json::object() : nlohmann::json{{"particles", 40}});
    const TrackState a = run(*opt, 2), b = run(*opt, 2);
    EXPECT_EQ(a.to_json(), b.to_json());
    if (name != "c2f") {
      EXPECT_NE(run(*opt, 2, 8).estimate, a.estimate) << "another seed, another track";
    }
    // Two more frames straight on, and from a copy that went through JSON text.
    TrackState straight = a;
    TrackState resumed = TrackState::from_json(nlohmann::json::parse(a.to_json().dump()));
    EXPECT_EQ(resumed.to_json(), a.to_json());
    for (int f = 0; f < 2; ++f) {
      opt->step(walk.space, objective.objective(), straight);
      opt->step(walk.space, objective.objective(), resumed);
    }
    EXPECT_EQ(resumed.estimate, straight.estimate);
    EXPECT_EQ(resumed.to_json().dump(), straight.to_json().dump());
  }
}

TEST_F(Optimizers, OptionsAndStateErrorsNameTheField) {
  using ::testing::HasSubstr;
  using ::testing::ThrowsMessage;
  EXPECT_THAT([] { make_optimizer("apf", {{"survival", 1.5}}); }, ThrowsMessage<Error>(HasSubstr("apf options: survival")));
  EXPECT_THAT([] { make_optimizer("pso", {{"particle", 10}}); }, ThrowsMessage<Error>(HasSubstr("particle is not an option")));
  EXPECT_THAT([] { make_optimizer("c2f", {{"beam", "two"}}); }, ThrowsMessage<Error>(HasSubstr("beam has the wrong type")));
  EXPECT_THAT([] { make_optimizer("simplex"); }, ThrowsMessage<Error>(HasSubstr("unknown optimizer 'simplex'")));
  const auto opt = make_optimizer("c2f");
  TrackState state = initial_track_state(start, 1);
  state.estimate[9] = walk.space.upper[9] + 1.0;
  EXPECT_THAT([&] { opt->step(walk.space, objective.objective(), state); },
              ThrowsMessage<Error>(HasSubstr("LeftElbow.hinge = 161 is outside its limits")));
  state.estimate[9] = NAN;
  EXPECT_THAT([&] { opt->step(walk.space, objective.objective(), state); }, ThrowsMessage<Error>(HasSubstr("not finite")));
  EXPECT_THAT([] { TrackState::from_json({{"frame", 1}}); }, ThrowsMessage<Error>(HasSubstr("missing key 'estimate'")));
  EXPECT_TRUE(objective.batch_sizes.empty());
}

TEST(OptimizerSummary, ReportsCarryTheFigures) {
  OptimizerSummary s;
  s.optimizer = "c2f";
  s.evaluations = 1234;
  s.batches = 17;
  s.best_score = -1.5;
  s.termination = "converged";
  EXPECT_THAT(s.brief(), ::testing::HasSubstr("1234 hypotheses in 17 batches"));
  EXPECT_THAT(s.full_report(), ::testing::HasSubstr("termination    converged"));
  EXPECT_EQ(s.to_json()["evaluations"], 1234);
}

}  // namespace
}  // namespace hypotrack
