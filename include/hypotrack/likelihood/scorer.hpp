#pragma once
// THE batched scoring function: a whole batch of poses in, one log-likelihood per
// hypothesis out, one renderer call for all of them. log L = Σ_views Σ_cues w_cue log p_cue
// + log priors, with the cues and weights of a LikelihoodConfig. The render-free terms
// (keypoints, priors) are scored first, and only the hypotheses they leave in contention are
// rendered (LikelihoodConfig::prefilter_margin).
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include <tbb/enumerable_thread_specific.h>

#include "hypotrack/likelihood/appearance.hpp"
#include "hypotrack/keypoints/model_keypoints.hpp"
#include "hypotrack/likelihood/config.hpp"
#include "hypotrack/likelihood/keypoint_cue.hpp"
#include "hypotrack/likelihood/priors.hpp"
#include "hypotrack/model/pose.hpp"
#include "hypotrack/render/renderer.hpp"

namespace hypotrack {

// Per hypothesis, each term already weighted (its share of log_likelihood) and summed over views.
struct CueTerms {
  double dynamic = 0;      // w log p_dynamic (eq. 6)
  double background = 0;   // w log p_background (eq. 11)
  double overlap = 0;      // w log overlap (Crombag 5.1)
  double silhouette = 0;   // w log p_silhouette (Jaeggli 9)
  double edge = 0;         // w log p_edge (Menezes 2.1)
  double keypoint = 0;     // − w × keypoint cost (keypoint_cue.hpp), over the views with detections
  double limits = 0;       // − w × limit penalty
  double stabiliser = 0;   // − λ_st ||x_def − x||²
  double collision = 0;    // − λ_co Σ penetration²
  double total = 0;        // = the log-likelihood
  // Raw values (averaged over views) for profiles and tests.
  double p_dynamic = 0, p_background = 0, p_overlap = 0, bc_silhouette = 0, edge_mean = 0;
  double keypoint_cost = 0;   // mean over the views with detections
  std::uint32_t model_pixels = 0;   // summed over views
  // False where the pre-filter (LikelihoodConfig::prefilter_margin) left it unrendered: its image
  // terms are then 0 and `total` adds the worst image terms rendered in its batch.
  bool rendered = true;
};

struct ScorerTimes {
  double render_ms = 0;   // the renderer call
  double host_ms = 0;     // everything else in score()
};

class Scorer {
public:
  // `pose_space` (may be null) gives the limits and the stabiliser; without it those priors are 0.
  // Keeps references to every argument.
  Scorer(Renderer& renderer, const Skeleton& skeleton, const BodyModel& body, const LikelihoodConfig& config,
         const PoseSpace* pose_space = nullptr);
  const LikelihoodConfig& config() const { return config_; }

  // Per frame: the views (working-size cameras), their observations and the appearance model.
  // The spans and the model must outlive the score() calls of this frame. Throws Error on a size
  // mismatch between a view and its observation, or a dynamic cue without an initialised model.
  void set_frame(std::span<const Camera> views, std::span<const ViewObservation> observations,
                 const AppearanceModel& appearance);
  // This frame's 2D keypoints, one entry per view of set_frame (which clears them), and where the
  // body's keypoints are. Both must outlive the score() calls of this frame; no call (or an empty
  // span) leaves the keypoint term 0. Throws Error on a count mismatch.
  void set_keypoints(const KeypointModel& model, std::span<const ViewKeypoints> per_view);
  // The stabiliser's x_def as channel values (default: the pose space's base).
  void set_rest_pose(std::span<const double> frame);

  // frames: n × skeleton.channel_count values; one renderer call for all n hypotheses.
  void score(std::span<const double> frames, std::span<double> log_likelihood, std::vector<CueTerms>* terms = nullptr);
  // score() of one pose whose labels come from the same renderer call, in the frame's views and
  // then in `more_views` (with their observations; the terms count the frame's views only):
  // last_result() holds the labels, the frame's views first. The tracker's one render of its
  // estimate per frame, which the appearance update and the overlays read.
  CueTerms score_with_labels(std::span<const double> frame, std::span<const Camera> more_views = {},
                             std::span<const ViewObservation> more_observations = {});

  const ScorerTimes& times() const { return times_; }          // of the last score()
  std::uint64_t hypotheses_scored() const { return scored_; }
  std::uint64_t hypotheses_rendered() const { return rendered_; }   // of those scored: the pre-filter's survivors
  const BatchResult& last_result() const { return result_; }

private:
  // Renders `frames` in `views` (the frame's views first) and scores them over the frame's views.
  void evaluate(std::span<const double> frames, std::span<double> log_likelihood, std::vector<CueTerms>* terms,
                std::span<const Camera> views, std::span<const ViewObservation> observations, bool labels);
  // One thread's working memory for render_free_terms.
  struct FreeTermScratch {
    std::vector<double> params;
    std::vector<glm::dmat4> parts;
    std::vector<Capsule> capsules;
  };
  // The terms that need no render (keypoints, limits, stabiliser, collision) of one pose; const,
  // so that a batch's hypotheses run on every core.
  void render_free_terms(std::span<const double> frame, CueTerms& t, FreeTermScratch& scratch) const;
  // The image terms of the `rendered`-th hypothesis of result_, over the frame's views.
  void image_terms(int rendered, bool counts, CueTerms& t) const;

  Renderer& renderer_;
  const Skeleton& skeleton_;
  const BodyModel& body_;
  LikelihoodConfig config_;
  const PoseSpace* pose_space_;
  CollisionPrior collision_;
  std::vector<double> rest_params_;
  std::span<const Camera> views_;
  std::span<const ViewObservation> observations_;
  std::vector<Camera> labelled_views_;   // score_with_labels: the frame's views and the more
  std::vector<ViewObservation> labelled_observations_;
  const AppearanceModel* appearance_ = nullptr;
  const KeypointModel* keypoint_model_ = nullptr;
  std::span<const ViewKeypoints> keypoints_;
  tbb::enumerable_thread_specific<FreeTermScratch> free_scratch_;
  RegionGroups part_groups_;
  std::vector<double> image_fg_;   // Σ_I fg per view, 1/255 units
  BatchResult result_;
  ScorerTimes times_;
  std::vector<CueTerms> terms_scratch_;   // a batch's terms when the caller wants none
  std::vector<int> rendered_index_;       // the batch's hypotheses the pre-filter kept, in order
  std::vector<double> rendered_frames_;   // their channel values, when some were left out
  std::uint64_t scored_ = 0, rendered_ = 0;
};

}  // namespace hypotrack
