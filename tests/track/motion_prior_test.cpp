// Motion priors: constant velocity, and the PCA walking prior learned from the committed CMU walk
// (it reconstructs held-out walking frames far better than the mean pose), its YAML file and the
// reader's errors; the generator's state round trip.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>
#include <iostream>
#include <sstream>
#include <unistd.h>

#include "hypotrack/track/motion_prior.hpp"
#include "hypotrack/util/error.hpp"
#include "track/track_fixtures.hpp"

namespace hypotrack {
namespace {

using ::testing::HasSubstr;
using ::testing::ThrowsMessage;
using track_test::Walk;

// Frames [begin, end) of the walk at 30 Hz (every 4th), in the model's DOFs.
std::vector<std::vector<double>> held_out(const Walk& w, const PcaPriorModel& m, int begin, int end) {
  std::vector<std::vector<double>> out;
  for (int f = begin; f < end; f += 4) {
    const auto x = w.params(f);
    std::vector<double> y;
    for (const auto& name : m.dofs)
      y.push_back(x[static_cast<std::size_t>(std::find(w.space.names.begin(), w.space.names.end(), name) - w.space.names.begin())]);
    out.push_back(y);
  }
  return out;
}

double rms(std::span<const double> a, std::span<const double> b) {
  double s = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) s += (a[i] - b[i]) * (a[i] - b[i]);
  return std::sqrt(s / static_cast<double>(a.size()));
}

TEST(PcaPrior, LearnedWalkReconstructsHeldOutFramesBetterThanTheMean) {
  const Walk w;
  PcaLearnOptions o;
  o.begin = 0;
  o.end = 600;   // learn on the first 5 s; the walk goes on to frame 800 or so, then stops
  const PcaPriorModel m = learn_pca_prior_from_bvh({track_test::walk_file()}, o);
  EXPECT_EQ(m.family, "3dsmax");
  EXPECT_EQ(m.dofs.size(), 16u);   // 22 less the root's 6
  EXPECT_EQ(m.training_frames, 150);
  EXPECT_NEAR(m.frame_rate, 30.0, 1e-3);   // 120.0005 Hz / 4
  EXPECT_GE(m.k(), 2);
  EXPECT_LT(m.k(), 16);
  double pca = 0.0, mean = 0.0;
  const auto test = held_out(w, m, 600, 800);
  for (const auto& x : test) {
    pca += rms(m.reconstruct(m.project(x)), x);
    mean += rms(m.mean, x);
  }
  pca /= static_cast<double>(test.size());
  mean /= static_cast<double>(test.size());
  std::cout << "held-out RMS error: PCA " << pca << " deg (" << m.k() << " components), mean pose " << mean << " deg\n";
  EXPECT_LT(pca, 0.5 * mean);
}

TEST(PcaPrior, PredictsHeldOutFramesBetterThanAStaticPose) {
  const Walk w;
  PcaLearnOptions o;
  o.end = 600;
  const PcaPriorModel m = learn_pca_prior_from_bvh({track_test::walk_file()}, o);
  const auto prior = make_pca_prior(m, w.space);
  double predicted = 0.0, still = 0.0;
  int frames = 0;
  std::vector<double> out(22);
  for (int f = 608; f < 800; f += 4, ++frames) {
    const auto prev = w.params(f - 8), cur = w.params(f - 4), next = w.params(f);
    prior->predict(w.space, cur, prev, out);
    predicted += rms(std::span(out).subspan(6), std::span(next).subspan(6));
    still += rms(std::span(cur).subspan(6), std::span(next).subspan(6));
  }
  std::cout << "held-out one-step RMS error: PCA prior " << predicted / frames << " deg, static pose " << still / frames << " deg\n";
  EXPECT_LT(predicted, 0.8 * still);
}

TEST(PcaPrior, CondensationFollowsAWalkingPeakWithIt) {
  // The peak of an analytic objective moves along held-out frames of the walk (30 Hz); condensation
  // with the PCA prior and with constant velocity follow it from the true first pose without
  // losing it (mean error within the peak's width). Measured, not a ranking: with 500 particles
  // the PCA prior is not the better of the two here (docs/tracking.md).
  const Walk w;
  PcaLearnOptions o;
  o.end = 600;
  const std::shared_ptr<const MotionPrior> priors[] = {make_pca_prior(learn_pca_prior_from_bvh({track_test::walk_file()}, o), w.space),
                                                       make_constant_velocity_prior({.damping = 0.5})};
  double mean_error[2] = {};
  for (int k = 0; k < 2; ++k) {
    track_test::PeakObjective objective;
    objective.space = &w.space;
    const auto opt = make_optimizer("condensation", {}, priors[k]);
    TrackState state = initial_track_state(w.params(600), 3);
    int frames = 0;
    for (int f = 604; f < 800; f += 4, ++frames) {
      objective.optimum = objective.decoy = w.params(f);
      opt->step(w.space, objective.objective(), state);
      mean_error[k] += track_test::rms_error_steps(w.space, state.estimate, objective.optimum);
    }
    mean_error[k] /= frames;
  }
  std::cout << "condensation on a walking peak: mean RMS error " << mean_error[0] << " steps with the PCA prior, "
            << mean_error[1] << " with constant velocity\n";
  EXPECT_LT(mean_error[0], 2.5);
  EXPECT_LT(mean_error[1], 2.5);
}

class PriorFile : public ::testing::Test {
protected:
  ~PriorFile() override { std::filesystem::remove_all(dir); }
  std::filesystem::path write(const std::string& text) const {
    std::ofstream(dir / "bad.yaml") << text;
    return dir / "bad.yaml";
  }
  std::filesystem::path dir = [] {
    auto d = std::filesystem::temp_directory_path() / ("hypotrack_prior_" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    return d;
  }();
};

TEST_F(PriorFile, YamlRoundTripsAndTheReaderNamesTheKey) {
  PcaLearnOptions o;
  o.max_components = 4;
  const PcaPriorModel m = learn_pca_prior_from_bvh({track_test::walk_file()}, o);
  EXPECT_EQ(m.k(), 4);
  write_pca_prior(dir / "walk.yaml", m);
  const PcaPriorModel r = read_pca_prior(dir / "walk.yaml");
  EXPECT_EQ(r.dofs, m.dofs);
  EXPECT_EQ(r.mean, m.mean);
  EXPECT_EQ(r.components, m.components);
  EXPECT_EQ(r.step_sigma, m.step_sigma);
  EXPECT_EQ(r.damping, m.damping);
  EXPECT_EQ(r.sources, std::vector<std::string>{"cmu_131_01_start_walk_stop.bvh"});

  std::ostringstream file;
  file << std::ifstream(dir / "walk.yaml").rdbuf();
  const std::string text = file.str();
  const auto without = [&](const std::string& key) {
    std::string t;
    std::istringstream lines(text);
    for (std::string line; std::getline(lines, line);)
      if (line.rfind(key + ":", 0) != 0) t += line + "\n";
    return t;
  };
  EXPECT_THAT([&] { read_pca_prior(write(without("mean"))); }, ThrowsMessage<Error>(HasSubstr("bad.yaml:2: 'mean' is missing")));
  EXPECT_THAT([&] { read_pca_prior(write(text + "colour: red\n")); }, ThrowsMessage<Error>(HasSubstr("'colour' is not a key")));
  // A list as a key: yaml-cpp's own bad conversion used to escape.
  EXPECT_THAT([&] { read_pca_prior(write(text + "? [a]\n: 1\n")); },
              ThrowsMessage<Error>(HasSubstr("a key must be a plain name, not a map or a list")));
  EXPECT_THAT([&] { read_pca_prior(write(without("damping") + "damping: fast\n")); },
              ThrowsMessage<Error>(HasSubstr("'damping' has the wrong type")));
  EXPECT_THAT([&] { read_pca_prior(dir / "none.yaml"); }, ThrowsMessage<Error>(HasSubstr("none.yaml: no such file")));
}

TEST(PcaPrior, NeedsItsDofsInTheSearchSpaceAndOneFamily) {
  const Walk w;
  PcaPriorModel m = learn_pca_prior_from_bvh({track_test::walk_file()}, {});
  m.dofs[3] = "Nowhere.hinge";
  EXPECT_THAT([&] { make_pca_prior(m, w.space); }, ThrowsMessage<Error>(HasSubstr("no DOF 'Nowhere.hinge'")));
  const auto jumps = std::filesystem::path(HYPOTRACK_DATA_DIR) / "mocap" / "cmu_01_01_forward_jumps.bvh";
  EXPECT_THAT([&] { learn_pca_prior_from_bvh({track_test::walk_file(), jumps}, {}); },
              ThrowsMessage<Error>(HasSubstr("cmu_01_01_forward_jumps.bvh: is a 'cgspeed' skeleton")));
}

TEST(ConstantVelocity, PredictsAndDrawsNoiseOfTheConfiguredSize) {
  const Walk w;
  const auto prior = make_constant_velocity_prior({.damping = 1.0, .noise_steps = 0.5});
  const auto cur = w.params(300), prev = w.params(296);
  std::vector<double> out(22);
  prior->predict(w.space, cur, prev, out);
  for (std::size_t d = 0; d < 22; ++d) EXPECT_NEAR(out[d], std::clamp(2 * cur[d] - prev[d], w.space.lower[d], w.space.upper[d]), 1e-12);
  // 4000 draws: the spread of the first DOF (unbounded) is 0.5 steps within 5%.
  Rng rng(11);
  const int n = 4000;
  std::vector<double> rows_cur, rows_prev;
  for (int i = 0; i < n; ++i) {
    rows_cur.insert(rows_cur.end(), cur.begin(), cur.end());
    rows_prev.insert(rows_prev.end(), cur.begin(), cur.end());
  }
  std::vector<double> draws(rows_cur.size());
  prior->sample(w.space, rows_cur, rows_prev, 1.0, rng, draws);
  double sq = 0.0;
  for (int i = 0; i < n; ++i) sq += std::pow(draws[static_cast<std::size_t>(i) * 22] - cur[0], 2);
  EXPECT_NEAR(std::sqrt(sq / n), 0.5 * w.space.step[0], 0.025 * w.space.step[0]);
}

TEST(Rng, StateRoundTripsAndDrawsAreStandard) {
  Rng a(42);
  for (int i = 0; i < 10; ++i) a.normal();
  Rng b = Rng::from_state(a.state());
  EXPECT_EQ(a, b);
  double sum = 0.0, sq = 0.0;
  for (int i = 0; i < 20000; ++i) {
    const double x = a.normal();
    EXPECT_EQ(x, b.normal());
    sum += x;
    sq += x * x;
  }
  EXPECT_NEAR(sum / 20000, 0.0, 0.03);
  EXPECT_NEAR(sq / 20000, 1.0, 0.04);
  EXPECT_THROW(Rng::from_state("not a state"), Error);
}

}  // namespace
}  // namespace hypotrack
