#include "hypotrack/likelihood/scorer.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <fmt/format.h>

#include "hypotrack/likelihood/similarity.hpp"
#include "hypotrack/util/error.hpp"

namespace hypotrack {
namespace {

using Clock = std::chrono::steady_clock;
double ms_between(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}
double render_free_sum(const CueTerms& t) { return t.keypoint + t.limits + t.stabiliser + t.collision; }
double image_sum(const CueTerms& t) { return t.dynamic + t.background + t.overlap + t.silhouette + t.edge; }

}  // namespace

Scorer::Scorer(Renderer& renderer, const Skeleton& skeleton, const BodyModel& body, const LikelihoodConfig& config,
               const PoseSpace* pose_space)
    : renderer_(renderer), skeleton_(skeleton), body_(body), config_(config), pose_space_(pose_space),
      collision_(skeleton, body), part_groups_(groups_per_part(body)) {
  config_.validate();
  if (pose_space_ != nullptr) {
    if (static_cast<int>(pose_space_->base.size()) != skeleton.channel_count)
      throw Error(fmt::format("scorer: the pose space's base has {} channels, the skeleton {}", pose_space_->base.size(),
                              skeleton.channel_count));
    rest_params_.resize(pose_space_->size());
    pose_space_->from_frame(pose_space_->base, rest_params_);
  }
}

void Scorer::set_rest_pose(std::span<const double> frame) {
  if (pose_space_ == nullptr) throw Error("scorer: a rest pose needs a pose space");
  if (static_cast<int>(frame.size()) != skeleton_.channel_count)
    throw Error(fmt::format("scorer: the rest pose has {} channels, the skeleton {}", frame.size(), skeleton_.channel_count));
  pose_space_->from_frame(frame, rest_params_);
}

void Scorer::set_frame(std::span<const Camera> views, std::span<const ViewObservation> observations,
                       const AppearanceModel& appearance) {
  if (views.empty()) throw Error("scorer: no views");
  if (views.size() != observations.size())
    throw Error(fmt::format("scorer: {} views but {} observations", views.size(), observations.size()));
  if (config_.dynamic_weight > 0.0 && !appearance.initialised())
    throw Error("scorer: p_dynamic is on (dynamic_weight > 0) but the appearance model is not initialised");
  image_fg_.assign(views.size(), 0.0);
  for (std::size_t v = 0; v < views.size(); ++v) {
    const ViewObservation& obs = observations[v];
    if (obs.width != views[v].width || obs.height != views[v].height)
      throw Error(fmt::format("scorer: view {} ('{}') is {}x{} but its observation is {}x{}", v, views[v].name,
                              views[v].width, views[v].height, obs.width, obs.height));
    const std::size_t pixels = static_cast<std::size_t>(obs.width) * obs.height;
    if (obs.bins.size() != pixels || obs.foreground.size() != pixels)
      throw Error(fmt::format("scorer: view {}: the observation's bins or foreground do not cover {}x{}", v, obs.width,
                              obs.height));
    if (config_.edge_weight > 0.0 && obs.edge_distance.size() != pixels)
      throw Error(fmt::format("scorer: view {}: the edge cue is on (edge_weight > 0) but the observation has no edge "
                              "distance image",
                              v));
    double sum = 0.0;
    for (std::uint8_t f : obs.foreground) sum += f;
    image_fg_[v] = sum;
  }
  views_ = views;
  observations_ = observations;
  appearance_ = &appearance;
  keypoint_model_ = nullptr;
  keypoints_ = {};
}

void Scorer::set_keypoints(const KeypointModel& model, std::span<const ViewKeypoints> per_view) {
  if (!per_view.empty() && per_view.size() != views_.size())
    throw Error(fmt::format("scorer: keypoints for {} views, but the frame has {}", per_view.size(), views_.size()));
  keypoint_model_ = &model;
  keypoints_ = per_view;
}

void Scorer::score(std::span<const double> frames, std::span<double> log_likelihood, std::vector<CueTerms>* terms) {
  evaluate(frames, log_likelihood, terms, views_, observations_, false);
}

CueTerms Scorer::score_with_labels(std::span<const double> frame, std::span<const Camera> more_views,
                                   std::span<const ViewObservation> more_observations) {
  if (more_views.size() != more_observations.size())
    throw Error(fmt::format("scorer: {} more views but {} observations", more_views.size(), more_observations.size()));
  labelled_views_.assign(views_.begin(), views_.end());
  labelled_views_.insert(labelled_views_.end(), more_views.begin(), more_views.end());
  labelled_observations_.assign(observations_.begin(), observations_.end());
  labelled_observations_.insert(labelled_observations_.end(), more_observations.begin(), more_observations.end());
  double ll = 0.0;
  std::vector<CueTerms> terms;
  evaluate(frame, std::span<double>(&ll, 1), &terms, labelled_views_, labelled_observations_, true);
  return terms.front();
}

void Scorer::evaluate(std::span<const double> frames, std::span<double> log_likelihood, std::vector<CueTerms>* terms,
                      std::span<const Camera> views, std::span<const ViewObservation> observations, bool labels) {
  const auto begin = Clock::now();
  if (appearance_ == nullptr) throw Error("scorer: score() before set_frame()");
  const int C = skeleton_.channel_count;
  if (frames.empty() || frames.size() % C != 0)
    throw Error(fmt::format("scorer: {} channel values are not a whole number of {}-channel frames", frames.size(), C));
  const int n = static_cast<int>(frames.size() / C);
  if (static_cast<int>(log_likelihood.size()) != n)
    throw Error(fmt::format("scorer: {} hypotheses but room for {} log-likelihoods", n, log_likelihood.size()));
  const bool dynamic = config_.dynamic_weight > 0.0;
  const bool counts = dynamic && config_.similarity != Similarity::Bhattacharyya;

  // The render-free terms (keypoints, priors) of every hypothesis first: forward kinematics only.
  std::vector<CueTerms>& all = terms != nullptr ? *terms : terms_scratch_;
  all.assign(static_cast<std::size_t>(n), CueTerms{});
  tbb::parallel_for(tbb::blocked_range<int>(0, n, 32), [&](const tbb::blocked_range<int>& range) {
    FreeTermScratch& scratch = free_scratch_.local();
    for (int h = range.begin(); h < range.end(); ++h)
      render_free_terms(frames.subspan(static_cast<std::size_t>(h) * C, C), all[static_cast<std::size_t>(h)], scratch);
  });
  double best_free = -INFINITY;
  for (const CueTerms& t : all) best_free = std::max(best_free, render_free_sum(t));
  // The pre-filter: a hypothesis whose render-free terms lie more than the margin below the
  // batch's best cannot be among the best unless its image terms make up that margin; it is not
  // rendered. The estimate's own render (labels) is never filtered.
  rendered_index_.clear();
  const double margin = config_.prefilter_margin;
  for (int h = 0; h < n; ++h) {
    if (labels || margin <= 0.0 || render_free_sum(all[static_cast<std::size_t>(h)]) >= best_free - margin)
      rendered_index_.push_back(h);
  }
  if (rendered_index_.empty())   // no finite render-free term to measure the margin from
    for (int h = 0; h < n; ++h) rendered_index_.push_back(h);
  const int r = static_cast<int>(rendered_index_.size());
  std::span<const double> rendered_frames = frames;
  if (r < n) {
    rendered_frames_.resize(static_cast<std::size_t>(r) * C);
    for (int i = 0; i < r; ++i)
      std::copy_n(frames.begin() + static_cast<std::ptrdiff_t>(rendered_index_[static_cast<std::size_t>(i)]) * C, C,
                  rendered_frames_.begin() + static_cast<std::ptrdiff_t>(i) * C);
    rendered_frames = rendered_frames_;
  }

  BatchRequest request;
  request.skeleton = &skeleton_;
  request.body = &body_;
  request.hypotheses = r;
  request.poses = rendered_frames;
  request.views = views;
  request.observations = observations;
  request.groups = dynamic ? &appearance_->groups() : &part_groups_;
  if (dynamic) request.reference = appearance_->reference();
  request.outputs.histograms = counts;
  request.outputs.labels = labels;
  const auto render_start = Clock::now();
  renderer_.render(request, result_);
  const auto render_end = Clock::now();

  double worst_image = INFINITY;   // of the rendered hypotheses
  for (int i = 0; i < r; ++i) {
    CueTerms& t = all[static_cast<std::size_t>(rendered_index_[static_cast<std::size_t>(i)])];
    image_terms(i, counts, t);
    worst_image = std::min(worst_image, image_sum(t));
  }
  std::size_t next = 0;
  for (int h = 0; h < n; ++h) {
    CueTerms& t = all[static_cast<std::size_t>(h)];
    const bool rendered = next < rendered_index_.size() && rendered_index_[next] == h;
    next += rendered ? 1 : 0;
    t.rendered = rendered;
    // Not rendered: its own render-free terms and the worst image terms rendered in the batch,
    // which ranks it below every rendered hypothesis (their render-free terms are all higher).
    // Added term by term, image terms first: with every hypothesis rendered the total is the
    // plain left-to-right sum of all nine terms, bit for bit.
    t.total = (rendered ? image_sum(t) : worst_image) + t.keypoint + t.limits + t.stabiliser + t.collision;
    log_likelihood[h] = t.total;
  }
  rendered_ += static_cast<std::uint64_t>(r);
  scored_ += static_cast<std::uint64_t>(n);
  const auto end = Clock::now();
  times_.render_ms = ms_between(render_start, render_end);
  times_.host_ms = ms_between(begin, end) - times_.render_ms;
}

void Scorer::render_free_terms(std::span<const double> frame, CueTerms& t, FreeTermScratch& scratch) const {
  if (pose_space_ != nullptr && (config_.limit_weight > 0.0 || config_.stabiliser_weight > 0.0)) {
    std::vector<double>& params = scratch.params;
    params.resize(pose_space_->size());
    pose_space_->from_frame(frame, params);
    t.limits = -config_.limit_weight * pose_space_->limit_penalty(params);
    double d2 = 0.0;
    for (std::size_t i = 0; i < params.size(); ++i) d2 += (params[i] - rest_params_[i]) * (params[i] - rest_params_[i]);
    t.stabiliser = -config_.stabiliser_weight * d2;
  }
  const bool collision = config_.collision_weight > 0.0;
  const bool keypoints = config_.keypoint_weight > 0.0 && !keypoints_.empty();
  if (!collision && !keypoints) return;
  // The parts' forward kinematics once, for both terms.
  scratch.parts.resize(body_.parts.size());
  body_.part_transforms(skeleton_, frame, scratch.parts);
  if (collision) t.collision = -config_.collision_weight * collision_.penalty(scratch.parts, scratch.capsules);
  if (keypoints) {
    std::array<glm::dvec3, kCocoKeypointCount> points;
    model_keypoints(*keypoint_model_, scratch.parts, points);
    const KeypointCueParams params{config_.keypoint_sigma, config_.keypoint_min_confidence};
    int seen = 0;
    for (std::size_t v = 0; v < views_.size(); ++v) {
      const ViewKeypoints& k = keypoints_[v];
      if (k.person_height <= 0) continue;
      const double cost = keypoint_cost(k, views_[v], points, params);
      t.keypoint -= config_.keypoint_weight * cost;
      t.keypoint_cost += cost;
      ++seen;
    }
    if (seen > 0) t.keypoint_cost /= seen;
  }
}

void Scorer::image_terms(int rendered, bool counts, CueTerms& t) const {
  const int V = static_cast<int>(views_.size()), G = result_.groups;
  const bool dynamic = config_.dynamic_weight > 0.0;
  const double fl = config_.floor, log_floor = std::log(fl);
  const auto safe_log = [&](double p) { return p > fl ? std::log(p) : log_floor; };
  const std::span<const float> reference = appearance_->reference();
  for (int v = 0; v < V; ++v) {
    const std::size_t item = result_.index(rendered, v);
    const SilhouetteStats& s = result_.silhouettes[item];
    const double pixels = s.model_pixels;
    t.model_pixels += s.model_pixels;
    if (dynamic) {
      // Eq. (6): the visibility-weighted mean similarity of the groups' histograms.
      double sum = 0.0;
      for (int g = 0; g < G; ++g) {
        const std::uint32_t np = result_.group_pixels[item * G + g];
        if (np == 0) continue;
        const double sim =
            counts ? similarity_counts(config_.similarity,
                                       {result_.histograms.data() + (item * G + g) * kColourBins,
                                        static_cast<std::size_t>(kColourBins)},
                                       reference.subspan(static_cast<std::size_t>(g) * kColourBins, kColourBins))
                   : result_.bhattacharyya[item * G + g];
        sum += np * sim;
      }
      const double p = pixels > 0 ? sum / pixels : 0.0;
      t.p_dynamic += p / V;
      t.dynamic += config_.dynamic_weight * safe_log(p);
    }
    // Σ_V fg / Σ_I fg, both in 1/255 units.
    const double p_bg = image_fg_[v] > 0.0 ? static_cast<double>(s.fg_sum) / image_fg_[v] : 0.0;
    t.p_background += p_bg / V;
    if (config_.background_weight > 0.0) t.background += config_.background_weight * safe_log(p_bg);
    const double overlap = pixels > 0 ? 1.0 - static_cast<double>(s.bg_sum) / (255.0 * pixels) : 0.0;
    t.p_overlap += overlap / V;
    if (config_.overlap_weight > 0.0) t.overlap += config_.overlap_weight * safe_log(overlap);
    // Jaeggli (8): BC of the model's uniform silhouette pdf and the foreground pdf; Σ_V √fg is
    // taken as Σ_V fg, exact for a binary map (the renderer sums fg, not √fg).
    const double bc = pixels > 0 && image_fg_[v] > 0.0
                          ? (static_cast<double>(s.fg_sum) / 255.0) / std::sqrt(pixels * image_fg_[v] / 255.0)
                          : 0.0;
    t.bc_silhouette += bc / V;
    if (config_.silhouette_weight > 0.0) {
      const double d = safe_log(bc);
      t.silhouette -= config_.silhouette_weight * d * d / (2.0 * config_.silhouette_sigma * config_.silhouette_sigma);
    }
    if (config_.edge_weight > 0.0) {
      // Menezes (2.1) with D the mean distance over the outline: the outline's length changes
      // with the pose, and a sum would favour small silhouettes.
      const double d = s.outline_pixels > 0 ? static_cast<double>(s.edge_sum) / s.outline_pixels : 255.0;
      t.edge_mean += d / V;
      t.edge -= config_.edge_weight * config_.edge_lambda * d * d / (2.0 * config_.edge_sigma * config_.edge_sigma);
    }
  }
}

}  // namespace hypotrack
