// The batched scorer on a real body and pose: a synthetic frame rendered from a known pose scores
// higher there than one sampling step away in each DOF of an upper arm, on both backends, and
// the two backends agree; the estimate's render with labels; the keypoint pre-filter; priors.
#include "hypotrack/likelihood/scorer.hpp"

#include <gtest/gtest.h>

#include "hypotrack/io/bvh.hpp"
#include "hypotrack/likelihood/synthetic.hpp"
#include "hypotrack/render/framing.hpp"
#include "hypotrack/util/error.hpp"

namespace hypotrack {
namespace {

struct RealScene {
  BvhFile bvh = read_bvh(std::string(HYPOTRACK_DATA_DIR) + "/mocap/cmu_131_01_start_walk_stop.bvh");
  BodyModel body = build_body_model(bvh.skeleton);
  std::vector<double> pose;
  PoseSpace space;
  std::vector<Camera> views;
  RealScene() {
    const int C = bvh.skeleton.channel_count;
    pose.assign(bvh.motion.values.begin() + 300 * C, bvh.motion.values.begin() + 301 * C);
    space = roberts22_pose_space(body, pose);
    // Two views, front and side, 160 × 120.
    views.push_back(front_camera(bvh.skeleton, body, pose, 160, 120, 0.8, 4.0, 0.4));
    views.push_back(front_camera(bvh.skeleton, body, pose, 160, 120, 0.8, 4.0, 0.4 + 1.5708));
  }
  // The DOFs at the right upper arm's joint.
  std::vector<int> upper_arm_dofs() const {
    const std::string joint = bvh.skeleton.joints[body.parts[body.find("right_upper_arm")].bone].name + ".";
    std::vector<int> out;
    for (int d = 0; d < space.size(); ++d)
      if (space.dofs[d].name.rfind(joint, 0) == 0) out.push_back(d);
    return out;
  }
};

// The scene rendered on Embree as the frame's observations, with the appearance learnt from it.
struct ObservedScene : RealScene {
  std::unique_ptr<Renderer> renderer = make_renderer(embree_options());
  SyntheticFrames frames = render_synthetic_frames(*renderer, bvh.skeleton, body, pose, views);
  LikelihoodConfig config;
  AppearanceModel appearance{config.appearance};
  ObservedScene() { appearance.initialise(*renderer, bvh.skeleton, body, pose, views, frames.observations); }
  static RendererOptions embree_options() {
    RendererOptions o;
    o.backend = "embree";
    return o;
  }
};

std::vector<double> scores_around(Renderer& renderer, const RealScene& s, double step_deg, std::vector<CueTerms>* terms) {
  const SyntheticFrames frames = render_synthetic_frames(renderer, s.bvh.skeleton, s.body, s.pose, s.views);
  LikelihoodConfig config;
  AppearanceModel appearance(config.appearance);
  appearance.initialise(renderer, s.bvh.skeleton, s.body, s.pose, s.views, frames.observations);
  Scorer scorer(renderer, s.bvh.skeleton, s.body, config, &s.space);
  scorer.set_frame(s.views, frames.observations, appearance);
  // Hypothesis 0: the true pose; then ± one step in each upper-arm DOF, all in one batch.
  std::vector<double> params(s.space.size());
  s.space.from_frame(s.pose, params);
  const int C = s.bvh.skeleton.channel_count;
  std::vector<double> batch(s.pose);
  for (int d : s.upper_arm_dofs())
    for (double sign : {-1.0, 1.0}) {
      std::vector<double> p = params;
      p[d] += sign * step_deg;
      batch.resize(batch.size() + C);
      s.space.to_frame(p, std::span(batch).last(C));
    }
  std::vector<double> ll(batch.size() / C);
  scorer.score(batch, ll, terms);
  EXPECT_EQ(scorer.hypotheses_scored(), ll.size());
  return ll;
}

TEST(Scorer, TruePoseBeatsOneStepInEachUpperArmDof) {
  RealScene s;
  ASSERT_EQ(s.upper_arm_dofs().size(), 3u);
  std::vector<std::vector<double>> per_backend;
  for (const char* backend : {"embree", "vulkan"}) {
    RendererOptions o;
    o.backend = backend;
    o.validation = true;
    std::unique_ptr<Renderer> renderer;
    try {
      renderer = make_renderer(o);
    } catch (const Error&) {
      continue;   // no Vulkan device: Embree alone
    }
    if (renderer->backend() != backend) continue;
    std::vector<CueTerms> terms;
    const std::vector<double> ll = scores_around(*renderer, s, 10.0, &terms);
    for (std::size_t h = 1; h < ll.size(); ++h)
      EXPECT_GT(ll[0], ll[h]) << backend << " hypothesis " << h;
    EXPECT_GT(terms[0].p_dynamic, 0.9) << backend;
    EXPECT_GT(terms[0].p_background, 0.8) << backend;
    per_backend.push_back(ll);
  }
  ASSERT_FALSE(per_backend.empty());
  if (per_backend.size() == 2) {
    for (std::size_t h = 0; h < per_backend[0].size(); ++h)
      EXPECT_NEAR(per_backend[0][h], per_backend[1][h], 0.02) << "hypothesis " << h;
  }
}

// score_with_labels: score()'s terms of one pose over the frame's views, and from the same call
// the labels in those views and in more (a view left out of the frame): label_request's labels.
TEST(Scorer, ScoresWithLabelsInTheFramesViewsAndMore) {
  ObservedScene s;
  Renderer* renderer = s.renderer.get();
  const SyntheticFrames& frames = s.frames;
  Scorer scorer(*renderer, s.bvh.skeleton, s.body, s.config, &s.space);
  const std::span<const Camera> views(s.views);
  const std::span<const ViewObservation> observations(frames.observations);
  scorer.set_frame(views.first(1), observations.first(1), s.appearance);
  std::vector<CueTerms> terms;
  double ll = 0.0;
  scorer.score(s.pose, std::span(&ll, 1), &terms);
  const CueTerms with_labels = scorer.score_with_labels(s.pose, views.subspan(1), observations.subspan(1));
  EXPECT_EQ(with_labels.total, ll);
  EXPECT_EQ(with_labels.model_pixels, terms[0].model_pixels);
  const BatchResult& labelled = scorer.last_result();
  ASSERT_EQ(labelled.views, 2);
  BatchResult plain;
  renderer->render(label_request(s.bvh.skeleton, s.body, s.pose, views), plain);
  EXPECT_EQ(labelled.labels, plain.labels);
  EXPECT_EQ(labelled.image_offsets, plain.image_offsets);
  EXPECT_THROW(scorer.score_with_labels(s.pose, views.subspan(1), {}), Error);
}

// The pre-filter (prefilter_margin): the keypoint term leaves far-off hypotheses unrendered; the
// rendered ones score exactly as without it, the others below every rendered one.
TEST(Scorer, PrefilterRendersOnlyTheHypothesesTheKeypointsLeaveInContention) {
  ObservedScene s;
  const KeypointModel model = default_keypoint_model(s.bvh.skeleton, s.body, s.pose);
  const auto truth = model_keypoints(s.bvh.skeleton, s.body, model, s.pose);
  std::vector<ViewKeypoints> detections;
  for (const Camera& view : s.views) detections.push_back({project_keypoints(view, truth), 100.0});
  // The true pose, then the right upper arm swung by 5° to 60° in each of its DOFs.
  std::vector<double> params(s.space.size()), batch(s.pose);
  s.space.from_frame(s.pose, params);
  const int C = s.bvh.skeleton.channel_count;
  for (int d : s.upper_arm_dofs())
    for (double deg : {-60.0, -20.0, -5.0, 5.0, 20.0, 60.0}) {
      std::vector<double> p = params;
      p[d] += deg;
      batch.resize(batch.size() + C);
      s.space.to_frame(p, std::span(batch).last(C));
    }
  const std::size_t n = batch.size() / C;
  const auto score = [&](double margin, std::vector<CueTerms>& terms, std::uint64_t& rendered) {
    LikelihoodConfig c = s.config;
    c.prefilter_margin = margin;
    Scorer scorer(*s.renderer, s.bvh.skeleton, s.body, c, &s.space);
    scorer.set_frame(s.views, s.frames.observations, s.appearance);
    scorer.set_keypoints(model, detections);
    std::vector<double> ll(n);
    scorer.score(batch, ll, &terms);
    EXPECT_EQ(scorer.hypotheses_scored(), n);
    rendered = scorer.hypotheses_rendered();
    return ll;
  };
  std::vector<CueTerms> all_terms, terms;
  std::uint64_t all_rendered = 0, rendered = 0;
  const std::vector<double> all = score(0.0, all_terms, all_rendered);
  const std::vector<double> filtered = score(0.05, terms, rendered);
  EXPECT_EQ(all_rendered, n);
  EXPECT_GT(rendered, 1u);
  EXPECT_LT(rendered, n);
  ASSERT_TRUE(terms[0].rendered);   // the true pose: the best render-free terms
  double worst_rendered = INFINITY, best_unrendered = -INFINITY;
  std::uint64_t counted = 0;
  for (std::size_t h = 0; h < n; ++h) {
    EXPECT_TRUE(all_terms[h].rendered);
    EXPECT_EQ(terms[h].keypoint, all_terms[h].keypoint) << h;
    if (terms[h].rendered) {
      EXPECT_EQ(filtered[h], all[h]) << h;
      worst_rendered = std::min(worst_rendered, filtered[h]);
      ++counted;
    } else {
      EXPECT_LT(terms[h].keypoint, terms[0].keypoint - 0.05) << h;
      best_unrendered = std::max(best_unrendered, filtered[h]);
    }
  }
  EXPECT_EQ(counted, rendered);
  EXPECT_LT(best_unrendered, worst_rendered);
  for (std::size_t h = 1; h < n; ++h) EXPECT_GT(filtered[0], filtered[h]) << h;
}

TEST(Priors, SegmentDistanceAndCollision) {
  EXPECT_NEAR(segment_distance({0, 0, 0}, {1, 0, 0}, {0.5, 1, 0}, {0.5, 2, 0}), 1.0, 1e-12);
  EXPECT_NEAR(segment_distance({0, 0, 0}, {1, 0, 0}, {2, 0, 1}, {2, 0, 3}), std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(segment_distance({0, 0, 0}, {1, 0, 0}, {0, 0.3, 0}, {1, 0.3, 0}), 0.3, 1e-12);   // parallel
  EXPECT_NEAR(segment_distance({0, 0, 0}, {0, 0, 0}, {0, 0, 2}, {0, 0, 2}), 2.0, 1e-12);       // points
  RealScene s;
  CollisionPrior collision(s.bvh.skeleton, s.body);
  EXPECT_FALSE(collision.pairs().empty());
  EXPECT_EQ(collision.penalty(s.pose), 0.0);   // a real walking pose does not self-intersect
  // Swing the right upper arm into the torso: the shoulder's DOFs far past the body.
  std::vector<double> params(s.space.size());
  s.space.from_frame(s.pose, params);
  double worst = 0.0;
  for (int d : s.upper_arm_dofs())
    for (double angle : {-90.0, 90.0}) {
      std::vector<double> p = params, frame(s.pose.size());
      p[d] += angle;
      s.space.to_frame(p, frame);
      worst = std::max(worst, collision.penalty(frame));
    }
  EXPECT_GT(worst, 0.0);
}

}  // namespace
}  // namespace hypotrack
