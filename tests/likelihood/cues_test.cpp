// Every cue on a constructed case with values known by hand (box_scene.hpp), the similarity
// measures, and the scorer's refusals.
#include <gtest/gtest.h>

#include <cmath>

#include "hypotrack/likelihood/scorer.hpp"
#include "hypotrack/likelihood/similarity.hpp"
#include "hypotrack/util/error.hpp"
#include "likelihood/box_scene.hpp"

namespace hypotrack {
namespace {

constexpr std::uint16_t kA = 100, kB = 700;

TEST(Similarity, HandComputedValues) {
  std::vector<float> p(kColourBins, 0.0f), q(kColourBins, 0.0f);
  p[kA] = p[kB] = 0.5f;
  q[kA] = 1.0f;
  EXPECT_NEAR(bhattacharyya(p, q), std::sqrt(0.5), 1e-7);
  EXPECT_NEAR(intersection(p, q), 0.5, 1e-7);
  EXPECT_NEAR(chi_square_similarity(p, q), 1.0 - 0.5 * (0.25 / 1.5 + 0.25 / 0.5), 1e-7);
  EXPECT_NEAR(bhattacharyya(q, q), 1.0, 1e-7);
  std::vector<std::uint32_t> counts(kColourBins, 0);
  counts[kA] = counts[kB] = 7;
  for (Similarity s : {Similarity::Bhattacharyya, Similarity::Intersection, Similarity::ChiSquare})
    EXPECT_NEAR(similarity_counts(s, counts, q), similarity(s, p, q), 1e-7);
}

// Left half of the image is foreground, the box's left half is colour A and its right half B;
// the appearance model learned the box all in A.
struct CueCase : test::BoxScene {
  std::unique_ptr<Renderer> renderer = make_renderer(test::options("embree", 1));
  AppearanceModel appearance;
  CueCase() {
    // Learn the box as all colour A, foreground everywhere.
    for (int y = 0; y < kSize; ++y)
      for (int x = 0; x < kSize; ++x) {
        bins[y * kSize + x] = kA;
        fg[y * kSize + x] = 255;
      }
    const ViewObservation learn = observation();
    appearance.initialise(*renderer, skeleton, body, pose, views, std::span(&learn, 1));
    for (int y = 0; y < kSize; ++y)
      for (int x = 0; x < kSize; ++x) {
        bins[y * kSize + x] = x < 32 ? kA : kB;
        fg[y * kSize + x] = x < 32 ? 255 : 0;
        edges[y * kSize + x] = 3;
      }
  }
};

TEST(Cues, ConstructedCaseMatchesHandValues) {
  CueCase c;
  ASSERT_EQ(c.appearance.group_count(), 1);   // identical histograms all merged
  LikelihoodConfig config;
  config.limit_weight = config.collision_weight = 0.0;
  config.overlap_weight = 1.0;
  config.silhouette_weight = 1.0;
  config.edge_weight = 1.0;
  Scorer scorer(*c.renderer, c.skeleton, c.body, config);
  const ViewObservation obs = c.observation();
  scorer.set_frame(c.views, std::span(&obs, 1), c.appearance);
  double ll = 0.0;
  std::vector<CueTerms> terms;
  scorer.score(c.pose, std::span(&ll, 1), &terms);
  const CueTerms& t = terms[0];
  ASSERT_EQ(t.model_pixels, 800u);
  EXPECT_NEAR(t.p_dynamic, std::sqrt(0.5), 1e-6);            // (400 A, 400 B) against all-A
  EXPECT_NEAR(t.p_background, 400.0 / 2048.0, 1e-12);        // Σ_V fg / Σ_I fg
  EXPECT_NEAR(t.p_overlap, 0.5, 1e-12);                      // 1 − Σ_V (1 − fg) / |V|
  EXPECT_NEAR(t.bc_silhouette, 400.0 / std::sqrt(800.0 * 2048.0), 1e-12);
  EXPECT_NEAR(t.edge_mean, 3.0, 1e-12);
  EXPECT_NEAR(t.dynamic, std::log(std::sqrt(0.5)), 1e-6);
  EXPECT_NEAR(t.background, std::log(400.0 / 2048.0), 1e-12);
  EXPECT_NEAR(t.overlap, std::log(0.5), 1e-12);
  EXPECT_NEAR(t.silhouette, -std::pow(std::log(0.3125), 2) / (2 * 0.3 * 0.3), 1e-9);
  EXPECT_NEAR(t.edge, -9.0 / (2 * 4.0 * 4.0), 1e-12);
  EXPECT_NEAR(ll, t.dynamic + t.background + t.overlap + t.silhouette + t.edge, 1e-12);

  // The other similarity measures in eq. (6), from the renderer's histograms.
  for (const auto& [s, expected] : {std::pair{Similarity::Intersection, 0.5},
                                    std::pair{Similarity::ChiSquare, 1.0 - 0.5 * (0.25 / 1.5 + 0.25 / 0.5)}}) {
    LikelihoodConfig other = config;
    other.similarity = s;
    Scorer scorer2(*c.renderer, c.skeleton, c.body, other);
    scorer2.set_frame(c.views, std::span(&obs, 1), c.appearance);
    scorer2.score(c.pose, std::span(&ll, 1), &terms);
    EXPECT_NEAR(terms[0].p_dynamic, expected, 1e-6) << similarity_name(s);
  }

  // Weights scale their terms; two identical views double every image term (sum of logs).
  LikelihoodConfig doubled = config;
  doubled.background_weight = 2.0;
  Scorer scorer3(*c.renderer, c.skeleton, c.body, doubled);
  const std::vector<Camera> two_views = {c.views[0], c.views[0]};
  const std::vector<ViewObservation> two_obs = {obs, obs};
  scorer3.set_frame(two_views, two_obs, c.appearance);
  scorer3.score(c.pose, std::span(&ll, 1), &terms);
  EXPECT_NEAR(terms[0].background, 4.0 * std::log(400.0 / 2048.0), 1e-12);
  EXPECT_NEAR(terms[0].dynamic, 2.0 * std::log(std::sqrt(0.5)), 1e-6);
}

TEST(Cues, RefusesMismatchedInput) {
  CueCase c;
  LikelihoodConfig config;
  Scorer scorer(*c.renderer, c.skeleton, c.body, config);
  ViewObservation obs = c.observation();
  obs.width = 32;
  try {
    scorer.set_frame(c.views, std::span(&obs, 1), c.appearance);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("view 0 ('box') is 64x64 but its observation is 32x64"), std::string::npos);
  }
  AppearanceModel empty(config.appearance);
  obs = c.observation();
  EXPECT_THROW(scorer.set_frame(c.views, std::span(&obs, 1), empty), Error);   // p_dynamic needs a model
  scorer.set_frame(c.views, std::span(&obs, 1), c.appearance);
  std::vector<double> ll(2);
  EXPECT_THROW(scorer.score(c.pose, ll), Error);   // 1 hypothesis, room for 2
  const std::vector<double> bad = {0.0, 0.0};
  EXPECT_THROW(scorer.score(bad, std::span(ll.data(), 1)), Error);   // not whole frames
}

}  // namespace
}  // namespace hypotrack
