// Region histograms, split/merge grouping (eqs. 7–9) and the update (eq. 12) on the constructed
// box scene, and the clothing prior table.
#include "hypotrack/likelihood/appearance.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <functional>
#include <numeric>

#include "hypotrack/util/error.hpp"
#include "likelihood/box_scene.hpp"

namespace hypotrack {
namespace {

constexpr std::uint16_t kA = 100, kB = 700, kC = 900;

struct Grouping : test::BoxScene {
  std::unique_ptr<Renderer> renderer = make_renderer(test::options("embree", 1));
  void paint(const std::function<std::uint16_t(int, int)>& bin) {
    for (int y = 0; y < kSize; ++y)
      for (int x = 0; x < kSize; ++x) {
        bins[y * kSize + x] = bin(x, y);
        fg[y * kSize + x] = 255;
      }
  }
  float ref(const AppearanceModel& m, int g, int bin) const { return m.reference()[g * kColourBins + bin]; }
};

TEST(Appearance, MergesIdenticalHistogramsAndSplitsAfterAColourChange) {
  Grouping s;
  AppearanceModel model;
  s.paint([](int, int) { return kA; });
  ViewObservation obs = s.observation();
  const AppearanceSummary first = model.initialise(*s.renderer, s.skeleton, s.body, s.pose, s.views, std::span(&obs, 1));
  EXPECT_GE(first.observed_regions, 8);   // the face towards the camera: 4 rows of 2
  EXPECT_EQ(first.groups, 1);
  EXPECT_EQ(first.merges, first.observed_regions - 1);
  EXPECT_FLOAT_EQ(s.ref(model, 0, kA), 1.0f);
  // Every atomic region of the part (seen or not) is in the group.
  for (std::uint16_t g : model.groups().group_of) EXPECT_EQ(g, 0);

  // The top half of the box turns to colour B: its regions split off and merge with each other.
  s.paint([](int, int y) { return y < 32 ? kB : kA; });
  obs = s.observation();
  const AppearanceSummary second = model.update(*s.renderer, s.skeleton, s.body, s.pose, s.views, std::span(&obs, 1));
  EXPECT_GT(second.splits, 0);
  EXPECT_EQ(second.groups, 2);
  for (int g = 0; g < model.group_count(); ++g) {
    const auto h = model.reference().subspan(g * kColourBins, kColourBins);
    EXPECT_NEAR(std::accumulate(h.begin(), h.end(), 0.0), 1.0, 1e-5);
  }
  EXPECT_TRUE(s.ref(model, 0, kA) == 1.0f || s.ref(model, 1, kA) == 1.0f);
  EXPECT_TRUE(s.ref(model, 0, kB) == 1.0f || s.ref(model, 1, kB) == 1.0f);
}

// initialise/update from labels the caller rendered (the tracker's one render of its estimate)
// give the model the renderer overloads give; a render without labels is refused.
TEST(Appearance, LearnsFromLabelsTheCallerRendered) {
  Grouping s;
  s.paint([](int, int) { return kA; });
  ViewObservation obs = s.observation();
  const std::span<const ViewObservation> observations(&obs, 1);
  AppearanceModel rendering, given;
  rendering.initialise(*s.renderer, s.skeleton, s.body, s.pose, s.views, observations);
  BatchRequest request = label_request(s.skeleton, s.body, s.pose, s.views);
  request.observations = observations;
  BatchResult result;
  s.renderer->render(request, result);
  given.initialise(s.body, labelled_views(result, observations));
  s.paint([](int, int y) { return y < 32 ? kB : kA; });
  obs = s.observation();
  const AppearanceSummary a = rendering.update(*s.renderer, s.skeleton, s.body, s.pose, s.views, observations);
  const AppearanceSummary b = given.update(s.body, labelled_views(result, observations));
  EXPECT_EQ(a.groups, b.groups);
  EXPECT_EQ(a.splits, b.splits);
  EXPECT_EQ(rendering.groups().group_of, given.groups().group_of);
  EXPECT_TRUE(std::equal(rendering.reference().begin(), rendering.reference().end(), given.reference().begin(),
                         given.reference().end()));
  BatchRequest geometry = request;
  geometry.outputs.labels = false;
  s.renderer->render(geometry, result);
  EXPECT_THROW(labelled_views(result, observations), Error);
}

TEST(Appearance, UpdateBlendsWithRateC) {
  Grouping s;
  AppearanceOptions o;
  o.update_rate = 0.2;
  AppearanceModel model(o);
  s.paint([](int, int) { return kA; });
  ViewObservation obs = s.observation();
  model.initialise(*s.renderer, s.skeleton, s.body, s.pose, s.views, std::span(&obs, 1));
  // A fine checkerboard of A and C: every region sees half of each (S = √½ > split threshold).
  s.paint([](int x, int y) { return (x + y) % 2 == 0 ? kA : kC; });
  obs = s.observation();
  const AppearanceSummary summary = model.update(*s.renderer, s.skeleton, s.body, s.pose, s.views, std::span(&obs, 1));
  EXPECT_EQ(summary.splits, 0);
  ASSERT_EQ(model.group_count(), 1);
  EXPECT_NEAR(s.ref(model, 0, kA), 0.2 * 0.5 + 0.8 * 1.0, 1e-3);   // eq. (12)
  EXPECT_NEAR(s.ref(model, 0, kC), 0.2 * 0.5, 1e-3);
  // Pixels too close to the background (p_f below update_foreground) do not update.
  s.paint([](int, int) { return kC; });
  std::fill(s.fg.begin(), s.fg.end(), 0);
  obs = s.observation();
  model.update(*s.renderer, s.skeleton, s.body, s.pose, s.views, std::span(&obs, 1));
  EXPECT_NEAR(s.ref(model, 0, kC), 0.1, 1e-3);
}

TEST(Appearance, TargetGroupsAndStateRoundTrip) {
  Grouping s;
  AppearanceOptions o;
  o.target_groups = 3;
  AppearanceModel model(o);
  s.paint([](int x, int y) { return static_cast<std::uint16_t>((x / 4 + y / 4) % 11 * 97); });   // many colours
  ViewObservation obs = s.observation();
  model.initialise(*s.renderer, s.skeleton, s.body, s.pose, s.views, std::span(&obs, 1));
  EXPECT_EQ(model.group_count(), 3);
  cv::FileStorage out(".yml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY);
  model.write(out, "appearance");
  cv::FileStorage in(out.releaseAndGetString(), cv::FileStorage::READ | cv::FileStorage::MEMORY);
  AppearanceModel restored(o);
  restored.read(in["appearance"]);
  EXPECT_EQ(restored.groups().group_of, model.groups().group_of);
  ASSERT_EQ(restored.reference().size(), model.reference().size());
  EXPECT_TRUE(std::equal(restored.reference().begin(), restored.reference().end(), model.reference().begin()));
}

TEST(Appearance, ClothingPriorTable) {
  const ClothingPrior prior = load_clothing_prior(std::string(HYPOTRACK_DATA_DIR) + "/likelihood/clothing_prior.yaml");
  test::BoxScene s;
  s.body.parts.push_back(test::make_part("head", PrimitiveKind::Ellipsoid, 0.1, 0.1, 1.0, 0.2, glm::dmat4(1.0)));
  s.body.parts.push_back(test::make_part("left_hand", PrimitiveKind::Ellipsoid, 0.05, 0.05, 1.0, 0.1, glm::dmat4(1.0)));
  // Table 1: neighbours around one part 0.9; head and hand 0.7.
  EXPECT_DOUBLE_EQ(prior(s.body, 0, 1), 0.9);                       // θ and θ + δθ
  EXPECT_DOUBLE_EQ(prior(s.body, 0, 7), 0.9);                       // wraps round θ
  EXPECT_DOUBLE_EQ(prior(s.body, 0, 8), 0.9);                       // l and l + δl
  EXPECT_DOUBLE_EQ(prior(s.body, 0, 10), 0.8);                      // same part, not touching
  EXPECT_DOUBLE_EQ(prior(s.body, s.body.region_base(1), s.body.region_base(2)), 0.7);
  EXPECT_DOUBLE_EQ(prior(s.body, 0, s.body.region_base(1)), prior.other);   // torso and head: not listed
  const auto bad = std::filesystem::temp_directory_path() / "hypotrack_bad_prior.yaml";
  { std::ofstream(bad) << "same_part: 1.5\n"; }
  try {
    load_clothing_prior(bad);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("'same_part' must be a prior in (0, 1]"), std::string::npos) << e.what();
  }
  // A list as a key: yaml-cpp's own bad conversion used to escape.
  { std::ofstream(bad) << "same_part: 0.8\n? [a, b]\n: 0.5\n"; }
  try {
    load_clothing_prior(bad);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), bad.string() + ":2: a key must be a plain name, not a map or a list");
  }
  std::filesystem::remove(bad);
}

}  // namespace
}  // namespace hypotrack
