// init's keypoint path on exact keypoints of real motion-capture poses: the projections of a
// skeleton's own COCO keypoints into a ring of cameras, so the only errors left are init's
// (triangulation, the template's proportions against another family's, the fit).
#include "hypotrack/init/initialise.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>

#include "hypotrack/keypoints/model_keypoints.hpp"
#include "hypotrack/util/error.hpp"
#include "init/init_scene.hpp"

namespace hypotrack {
namespace {

struct Scene : init_test::PosedMotion {
  std::vector<Camera> cameras;
  std::vector<KeypointSet> keypoints;
};

// World keypoints `points` as every camera's detections (confidence 0.9).
std::vector<KeypointSet> projected(std::span<const Camera> cameras, std::span<const glm::dvec3> points) {
  std::vector<KeypointSet> out;
  for (const Camera& c : cameras) {
    KeypointSet k;
    for (int p = 0; p < kCocoKeypointCount; ++p) {
      const glm::dvec2 uv = c.project_distorted(points[static_cast<std::size_t>(p)]);
      k[static_cast<std::size_t>(p)] = {static_cast<float>(uv.x - 0.5), static_cast<float>(uv.y - 0.5), 0.9f};
    }
    out.push_back(k);
  }
  return out;
}

std::array<glm::dvec3, kCocoKeypointCount> true_keypoints(const init_test::PosedMotion& m) {
  return model_keypoints(m.bvh.skeleton, m.body, default_keypoint_model(m.bvh.skeleton, m.body, m.frame), m.frame);
}

// Motion `file` at `frame`, seen by `views` cameras on a 4 m ring about the pelvis, 640×480.
Scene scene(const std::string& file, int frame, int views) {
  Scene s{init_test::posed_motion(file, frame), {}, {}};
  const glm::dvec3 centre = s.markers[0];
  for (int v = 0; v < views; ++v) {
    const double a = 0.6 + v * 2.0 * M_PI / views;
    const glm::dvec3 eye = centre + glm::dvec3(4.0 * std::cos(a), 0.6, 4.0 * std::sin(a));
    s.cameras.push_back(look_at_camera(640, 480, eye, centre, 2.0, 0.8));
    s.cameras.back().name = "cam" + std::to_string(v + 1);
  }
  s.keypoints = projected(s.cameras, true_keypoints(s));
  return s;
}

using init_test::found_markers;
using init_test::mpjpe_mm;

TEST(Triangulate, RecoversPointsAndLeavesOutAViewThatSawSomethingElse) {
  Scene s = scene("cmu_01_01_forward_jumps.bvh", 300, 4);
  s.keypoints[2][9].x += 80.0f;   // camera 3's left wrist is another person's
  const TriangulatedKeypoints t = triangulate_keypoints(s.cameras, s.keypoints, InitOptions{});
  const auto truth = model_keypoints(s.bvh.skeleton, s.body, default_keypoint_model(s.bvh.skeleton, s.body, s.frame), s.frame);
  for (int k = 0; k < kCocoKeypointCount; ++k) {
    ASSERT_TRUE(t[static_cast<std::size_t>(k)].valid) << k;
    EXPECT_LT(glm::length(t[static_cast<std::size_t>(k)].position - truth[static_cast<std::size_t>(k)]), 1e-3) << k;
    EXPECT_EQ(t[static_cast<std::size_t>(k)].views.size(), k == 9 ? 3u : 4u) << k;
  }
}

// The template (CMU subject 131, 3dsMax) scaled to subjects of other families and sizes.
// Each view's candidates as a detector without a hint finds them: a more confident bystander
// first (another pose, somewhere else in each view, as a single-person model's whole-image
// pass takes whoever stands out), then the person.
std::vector<std::vector<KeypointSet>> with_bystanders(const Scene& s, int bystanders) {
  const init_test::PosedMotion other = init_test::posed_motion("cmu_60_12_salsa_lead_scaled.bvh", 800);
  std::vector<std::vector<KeypointSet>> out;
  for (std::size_t v = 0; v < s.cameras.size(); ++v) {
    out.emplace_back();
    for (int b = 0; b < bystanders; ++b) {
      auto points = true_keypoints(other);
      const glm::dvec3 shift(1.5 * std::cos(v + 2.0 * b), 0.0, 1.5 * std::sin(v + 2.0 * b));
      for (glm::dvec3& p : points) p += shift + s.markers[0] - other.markers[0];
      KeypointSet k = projected(std::span(&s.cameras[v], 1), points).front();
      for (Keypoint2D& p : k) p.confidence = 0.95f;
      out.back().push_back(k);
    }
    out.back().push_back(s.keypoints[v]);
  }
  return out;
}

TEST(ChoosePeople, TakesThePersonTheViewsAgreeOn) {
  for (const int views : {4, 8}) {   // 2^4 combinations scored, 3^8 more than kMaxCombinations
    const Scene s = scene("cmu_01_01_forward_jumps.bvh", 300, views);
    const int bystanders = views == 4 ? 1 : 2;
    const std::vector<KeypointSet> chosen = choose_people(s.cameras, with_bystanders(s, bystanders), InitOptions{});
    ASSERT_EQ(chosen.size(), s.cameras.size());
    for (std::size_t v = 0; v < s.cameras.size(); ++v)
      for (int k = 0; k < kCocoKeypointCount; ++k)
        EXPECT_EQ(chosen[v][static_cast<std::size_t>(k)].x, s.keypoints[v][static_cast<std::size_t>(k)].x) << views << " " << v << " " << k;
  }
  // One view has nothing to agree with: the tallest in the image whose torso is seen, not the
  // more confident bystander farther off; a view without any candidate: nothing.
  const Scene one = scene("cmu_01_01_forward_jumps.bvh", 300, 1);
  auto candidates = with_bystanders(one, 1);
  for (Keypoint2D& k : candidates[0][0]) k.y = 0.5f * (k.y - 240.0f) + 240.0f;   // half as tall
  EXPECT_EQ(choose_people(one.cameras, candidates, InitOptions{})[0][0].x, one.keypoints[0][0].x);
  for (const int torso : {5, 6, 11, 12}) candidates[0][1][static_cast<std::size_t>(torso)].confidence = 0.1f;
  EXPECT_EQ(choose_people(one.cameras, candidates, InitOptions{})[0][0].x, candidates[0][0][0].x);
  // A file listing thousands of people: the most confident kMaxCandidates of each view, at once.
  const Scene four = scene("cmu_01_01_forward_jumps.bvh", 300, 4);
  auto crowd = with_bystanders(four, 2000);
  for (std::size_t v = 0; v < crowd.size(); ++v)
    for (std::size_t b = 0; b + 1 < crowd[v].size(); ++b)
      for (Keypoint2D& k : crowd[v][b]) k.confidence = b < 10 ? 0.95f : 0.5f;
  const auto t0 = std::chrono::steady_clock::now();
  const std::vector<KeypointSet> picked = choose_people(four.cameras, crowd, InitOptions{});
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 10.0);
  for (std::size_t v = 0; v < four.cameras.size(); ++v) EXPECT_EQ(picked[v][0].x, four.keypoints[v][0].x) << v;
  Scene two = scene("cmu_01_01_forward_jumps.bvh", 300, 2);
  const std::vector<std::vector<KeypointSet>> none(2);
  for (const KeypointSet& k : choose_people(two.cameras, none, InitOptions{}))
    for (const Keypoint2D& p : k) EXPECT_EQ(p.confidence, 0.0f);
}

TEST(Initialise, FindsThePoseAndHeightOfOtherSkeletonsFromFourViews) {
  for (const auto& [file, frame] : {std::pair{"cmu_01_01_forward_jumps.bvh", 300}, std::pair{"cmu_60_12_salsa_lead_scaled.bvh", 800},
                                    std::pair{"cmu_02_01_walk_iclone.bvh", 70}}) {
    const Scene s = scene(file, frame, 4);
    const InitResult r = initialise_from_keypoints(s.cameras, s.keypoints, InitOptions{});
    const double truth_height = stature_m(s.bvh.skeleton, s.body, s.frame);
    const double error = mpjpe_mm(found_markers(r), s.markers);
    std::cout << file << "@" << frame << ": MPJPE " << error << " mm, height " << r.height_m << " m (truth " << truth_height << ")\n";
    EXPECT_LT(error, 25.0) << file;
    EXPECT_NEAR(r.height_m, truth_height, 0.03) << file;
  }
}

// A first frame whose knees MoveNet put 12 cm down the shanks (in every view alike, so the
// triangulation keeps them): alone it measures the thighs long and the shanks short; with four
// later frames of exact keypoints each side's median is right again.
TEST(Initialise, MeasuresTheSkeletonOnLaterFramesToo) {
  Scene s = scene("cmu_01_01_forward_jumps.bvh", 300, 4);
  auto spoiled = true_keypoints(s);
  for (const auto [knee, ankle] : {std::pair{13, 15}, std::pair{14, 16}})
    spoiled[knee] += 0.12 * glm::normalize(spoiled[ankle] - spoiled[knee]);
  s.keypoints = projected(s.cameras, spoiled);
  std::vector<std::vector<KeypointSet>> later;
  for (const int frame : {306, 312, 318, 324}) later.push_back(projected(s.cameras, true_keypoints(init_test::posed_motion("cmu_01_01_forward_jumps.bvh", frame))));
  const auto truth = true_keypoints(s);
  const double thigh = glm::length(truth[11] - truth[13]), shank = glm::length(truth[13] - truth[15]);
  const auto measured = [](const InitResult& r, const char* segment) { return r.report["segments"][segment]["measured_m"][0].get<double>(); };

  const InitResult alone = initialise_from_keypoints(s.cameras, s.keypoints, InitOptions{});
  EXPECT_GT(measured(alone, "thigh"), thigh + 0.06);   // the knee bends: less than the 12 cm
  EXPECT_NEAR(measured(alone, "shank"), shank - 0.12, 0.005);
  EXPECT_EQ(alone.report["sizing_frames"], 1);

  const InitResult sized = initialise_from_keypoints(s.cameras, s.keypoints, InitOptions{}, nullptr, {}, later);
  EXPECT_EQ(sized.report["sizing_frames"], 5);
  EXPECT_EQ(sized.report["segments"]["thigh"]["frames"], nlohmann::json({5, 5}));
  // The thigh's length changes a little with the pose (the model keypoints are fixed to bones).
  EXPECT_NEAR(measured(sized, "thigh"), thigh, 0.01);
  EXPECT_NEAR(measured(sized, "shank"), shank, 0.01);
  const double truth_height = stature_m(s.bvh.skeleton, s.body, s.frame);
  std::cout << "height alone " << alone.height_m << " m, with later frames " << sized.height_m << " m (truth " << truth_height << ")\n";
  EXPECT_GT(std::abs(alone.height_m - truth_height), 0.04);
  EXPECT_NEAR(sized.height_m, truth_height, 0.02);
}

TEST(Initialise, FindsThePoseFromOneViewGivenTheHeight) {
  const Scene s = scene("cmu_01_01_forward_jumps.bvh", 300, 1);
  InitOptions o;
  o.height_m = stature_m(s.bvh.skeleton, s.body, s.frame);
  const InitResult r = initialise_from_keypoints(s.cameras, s.keypoints, o);
  const double error = mpjpe_mm(found_markers(r), s.markers, true);
  std::cout << "one view: root-aligned MPJPE " << error << " mm\n";
  EXPECT_LT(error, 60.0);
  EXPECT_NEAR(r.height_m, o.height_m, 0.01);
}

TEST(Initialise, KeepsAGivenSkeletonsLengths) {
  const Scene s = scene("cmu_01_01_forward_jumps.bvh", 300, 4);
  const BvhFile given = s.bvh;
  const InitResult r = initialise_from_keypoints(s.cameras, s.keypoints, InitOptions{}, &given);
  ASSERT_EQ(r.pose.skeleton.skeleton.joints.size(), given.skeleton.joints.size());
  for (std::size_t j = 0; j < given.skeleton.joints.size(); ++j)
    EXPECT_EQ(r.pose.skeleton.skeleton.joints[j].offset, given.skeleton.joints[j].offset);
  const double error = mpjpe_mm(found_markers(r), s.markers);
  std::cout << "own skeleton: MPJPE " << error << " mm\n";
  EXPECT_LT(error, 20.0);
}

TEST(Initialise, NamesTheTorsoKeypointItCannotPlace) {
  Scene s = scene("cmu_01_01_forward_jumps.bvh", 300, 2);
  for (KeypointSet& k : s.keypoints) k[11].confidence = k[5].confidence = 0.1f;   // one side of the torso hidden
  try {
    (void)initialise_from_keypoints(s.cameras, s.keypoints, InitOptions{});
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "init: the left_shoulder and the left_hip are not seen consistently in two views (confidence ≥ 0.3), so the torso cannot be placed");
  }
  InitOptions bad;
  bad.height_m = 3.0;
  EXPECT_THROW(bad.validate(), Error);
}

}  // namespace
}  // namespace hypotrack
