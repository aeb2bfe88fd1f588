// The batched scorer on a real body and pose: a synthetic frame rendered from a known pose scores
// higher there than one sampling step away in each DOF of an upper arm, on both backends, and
// the two backends agree; priors.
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
  RealScene s;
  RendererOptions o;
  o.backend = "embree";
  const auto renderer = make_renderer(o);
  const SyntheticFrames frames = render_synthetic_frames(*renderer, s.bvh.skeleton, s.body, s.pose, s.views);
  LikelihoodConfig config;
  AppearanceModel appearance(config.appearance);
  appearance.initialise(*renderer, s.bvh.skeleton, s.body, s.pose, s.views, frames.observations);
  Scorer scorer(*renderer, s.bvh.skeleton, s.body, config, &s.space);
  const std::span<const Camera> views(s.views);
  const std::span<const ViewObservation> observations(frames.observations);
  scorer.set_frame(views.first(1), observations.first(1), appearance);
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
