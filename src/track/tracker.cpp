#include "hypotrack/track/tracker.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fmt/format.h>
#include <fstream>
#include <utility>

#include "hypotrack/render/batch_setup.hpp"
#include "hypotrack/util/error.hpp"
#include "hypotrack/util/limits.hpp"

namespace hypotrack {
namespace {

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point start) { return std::chrono::duration<double, std::milli>(Clock::now() - start).count(); }

void check_finite(std::span<const double> frame, const Skeleton& skeleton, const std::string& where) {
  for (const Joint& joint : skeleton.joints)
    for (std::size_t c = 0; c < joint.channels.size(); ++c)
      if (!std::isfinite(frame[static_cast<std::size_t>(joint.first_channel) + c]))
        throw Error(fmt::format("{}: {}.{} of the initial pose is not finite", where, joint.name,
                                channel_name(joint.channels[c])));
}

// An OpenCV FileStorage written to memory (JSON), as a string for the state; matrices as base64
// of their bytes (exact, and no float-to-text conversion per histogram bin).
template <class Write>
std::string storage_text(Write&& write) {
  cv::FileStorage fs(".json", cv::FileStorage::WRITE_BASE64 | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_JSON);
  write(fs);
  return fs.releaseAndGetString();
}

const nlohmann::json& key(const nlohmann::json& j, const char* name) {
  const auto it = j.find(name);
  if (it == j.end()) throw Error(fmt::format("tracker state: missing key '{}'", name));
  return *it;
}

}  // namespace

void TrackerOptions::validate() const {
  const auto names = optimizer_names();
  if (std::find(names.begin(), names.end(), optimizer) == names.end())
    throw Error(fmt::format("track: --optimizer '{}' is not one of c2f, apf, condensation, pso", optimizer));
  if (hypotheses < 0) throw Error(fmt::format("track: --hypotheses {} must be positive", hypotheses));
  check_limit("track: --hypotheses", hypotheses, kMaxHypotheses);
  if (hypotheses > 0 && optimizer == "c2f")
    throw Error("track: --hypotheses sets the particles of apf, condensation and pso; c2f's samples follow its options");
  if (work_size.width < 0 || work_size.height < 0 || (work_size.width == 0) != (work_size.height == 0))
    throw Error(fmt::format("track: --work-size {}x{} must be positive", work_size.width, work_size.height));
  if (coarse_work_size.width < 0 || coarse_work_size.height < 0 ||
      (coarse_work_size.width == 0) != (coarse_work_size.height == 0))
    throw Error(fmt::format("track: --coarse-work-size {}x{} must be positive", coarse_work_size.width,
                            coarse_work_size.height));
  if (!(scale > 0.0 && scale <= 1.0)) throw Error(fmt::format("track: scale {} must be in (0, 1]", scale));
  if (backend != "auto" && backend != "vulkan" && backend != "embree")
    throw Error(fmt::format("track: --backend '{}' is not one of auto, vulkan, embree", backend));
  if (background_frames < 1) throw Error(fmt::format("track: background_frames {} must be at least 1", background_frames));
  try {
    BackgroundOptions background;
    background.threshold = foreground_threshold;
    background.validate();
  } catch (const Error& e) {
    throw Error(fmt::format("track: --foreground-threshold {}: {}", foreground_threshold, e.what()));
  }
  if (empty_frames < 0) throw Error(fmt::format("track: --empty-frames {} must be >= 0", empty_frames));
  if (empty_frames > 0 && !background.empty())
    throw Error("track: give --empty-frames or --background (the empty scene), not both");
  if (!(lost_view_foreground >= 0.0 && lost_view_foreground < 1.0))
    throw Error(fmt::format("track: lost_view_foreground {} must be in [0, 1)", lost_view_foreground));
  if (!optimizer_options.is_object()) throw Error("track: the optimizer options must be a JSON object");
  if (!(root_pivot >= 0.0 && root_pivot <= 1.0)) throw Error(fmt::format("track: --root-pivot {} must be in [0, 1]", root_pivot));
  if (fit_shape) shape_fit.validate();
}

// The skeleton (joint names, channels) of two files must agree for a motion of one to drive the other.
void check_same_skeleton(const Skeleton& own, const Skeleton& other, const std::string& where, std::string_view what) {
  if (own.joints.size() != other.joints.size() || own.channel_count != other.channel_count)
    throw Error(fmt::format("{}: {} has {} joints and {} channels, the skeleton {} and {}", where, what,
                            other.joints.size(), other.channel_count, own.joints.size(), own.channel_count));
  for (std::size_t j = 0; j < own.joints.size(); ++j)
    if (own.joints[j].name != other.joints[j].name || own.joints[j].channels != other.joints[j].channels)
      throw Error(fmt::format("{}: joint {} of {} is '{}', of the skeleton '{}' (or their channels differ)", where, j,
                              what, other.joints[j].name, own.joints[j].name));
}

InitialPose initial_pose_from_bvh(const std::string& file_and_frame, const std::filesystem::path& skeleton) {
  const auto colon = file_and_frame.rfind(':');
  if (colon == std::string::npos || colon + 1 == file_and_frame.size())
    throw Error(fmt::format("--init-bvh '{}': expected FILE:FRAME", file_and_frame));
  const std::filesystem::path file = file_and_frame.substr(0, colon);
  int frame = 0;
  try {
    std::size_t used = 0;
    frame = std::stoi(file_and_frame.substr(colon + 1), &used);
    if (used != file_and_frame.size() - colon - 1) throw std::invalid_argument("trailing text");
  } catch (const std::exception&) {
    throw Error(fmt::format("--init-bvh '{}': the frame after ':' is not an integer", file_and_frame));
  }
  BvhFile bvh = read_bvh(file);
  if (frame < 0 || frame >= bvh.motion.frame_count)
    throw Error(fmt::format("{}: frame {} is out of range (the motion has {} frames)", file.string(), frame,
                            bvh.motion.frame_count));
  InitialPose init;
  const auto values = bvh.motion.frame(frame);
  init.frame.assign(values.begin(), values.end());
  init.source = fmt::format("{}:{}", file.string(), frame);
  if (!skeleton.empty()) {
    BvhFile own = read_bvh(skeleton);
    check_same_skeleton(own.skeleton, bvh.skeleton, init.source, "the initial pose");
    bvh = std::move(own);
  }
  check_finite(init.frame, bvh.skeleton, init.source);
  bvh.motion.values = init.frame;
  bvh.motion.frame_count = 1;
  init.skeleton = std::move(bvh);
  return init;
}

InitialPose initial_pose_from_json(const std::filesystem::path& pose_json, const std::filesystem::path& skeleton,
                                   const std::filesystem::path& body) {
  if (skeleton.empty()) throw Error(fmt::format("{}: --init POSE.json needs --skeleton FILE.bvh", pose_json.string()));
  std::ifstream in(pose_json);
  if (!in) throw Error(fmt::format("{}: cannot open the initial pose", pose_json.string()));
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw Error(fmt::format("{}: not JSON ({})", pose_json.string(), e.what()));
  }
  if (!j.is_object()) throw Error(fmt::format("{}: the initial pose must be a JSON object", pose_json.string()));
  InitialPose init;
  init.skeleton = read_bvh(skeleton);
  init.source = pose_json.string();
  const Skeleton& s = init.skeleton.skeleton;
  const auto first = init.skeleton.motion.frame(0);
  init.frame.assign(first.begin(), first.end());
  for (const auto& [k, v] : j.items())
    if (k != "channels" && k != "dofs") throw Error(fmt::format("{}: unknown key '{}'", init.source, k));
  if (const auto it = j.find("channels"); it != j.end()) {
    if (!it->is_array() || static_cast<int>(it->size()) != s.channel_count)
      throw Error(fmt::format("{}: 'channels' must be an array of the skeleton's {} channel values", init.source,
                              s.channel_count));
    for (int c = 0; c < s.channel_count; ++c) {
      if (!(*it)[c].is_number()) throw Error(fmt::format("{}: channels[{}] is not a number", init.source, c));
      init.frame[static_cast<std::size_t>(c)] = (*it)[c].get<double>();
    }
  }
  if (const auto it = j.find("dofs"); it != j.end()) {
    if (!it->is_object()) throw Error(fmt::format("{}: 'dofs' must be an object of DOF name: value", init.source));
    const PoseSpace pose = roberts22_pose_space(build_body_model(s, body), init.frame);
    std::vector<double> x(static_cast<std::size_t>(pose.size()));
    pose.from_frame(init.frame, x);
    for (const auto& [name, value] : it->items()) {   // an init-capture: clang 14 cannot capture a binding
      const auto d = std::find_if(pose.dofs.begin(), pose.dofs.end(), [&key = name](const Dof& dof) { return dof.name == key; });
      if (d == pose.dofs.end()) throw Error(fmt::format("{}: dofs: '{}' is not one of Roberts' 22 DOFs", init.source, name));
      if (!value.is_number()) throw Error(fmt::format("{}: dofs.{} is not a number", init.source, name));
      const double v = value.get<double>();
      if (!std::isfinite(v) || v < d->lower || v > d->upper)
        throw Error(fmt::format("{}: dofs.{} = {} is outside its limits [{}, {}]", init.source, name, v, d->lower, d->upper));
      x[static_cast<std::size_t>(d - pose.dofs.begin())] = v;
    }
    pose.to_frame(x, init.frame);
  }
  check_finite(init.frame, s, init.source);
  init.skeleton.motion.values = init.frame;
  init.skeleton.motion.frame_count = 1;
  return init;
}

namespace {

nlohmann::json terms_json(const CueTerms& t) {
  return {{"dynamic", t.dynamic},
          {"background", t.background},
          {"overlap", t.overlap},
          {"silhouette", t.silhouette},
          {"edge", t.edge},
          {"limits", t.limits},
          {"stabiliser", t.stabiliser},
          {"collision", t.collision},
          {"p_dynamic", t.p_dynamic},
          {"p_background", t.p_background},
          {"model_pixels", t.model_pixels}};
}

}  // namespace

nlohmann::json coarse_size_json(const Tracker& tracker) {
  const cv::Size s = tracker.coarse_work_size();
  return s.width > 0 ? nlohmann::json{s.width, s.height} : nlohmann::json(nullptr);
}

nlohmann::json FrameRecord::to_json(const SearchSpace& space) const {
  nlohmann::json dof = nlohmann::json::object();
  for (std::size_t d = 0; d < dofs.size(); ++d) dof[space.names[d]] = dofs[d];
  nlohmann::json marker = nlohmann::json::object();
  const auto names = humaneva_marker_names();
  for (std::size_t m = 0; m < markers.size(); ++m) marker[std::string(names[m])] = {markers[m].x, markers[m].y, markers[m].z};
  nlohmann::json lost = nlohmann::json::array();
  for (int v : lost_views) lost.push_back(fmt::format("cam{}", v + 1));
  nlohmann::json j = {{"frame", frame},
                      {"dofs", dof},
                      {"markers", marker},
                      {"score", terms.total},
                      {"terms", terms_json(terms)},
                      {"hypotheses", search.evaluations},
                      {"batches", search.batches},
                      {"termination", search.optimizer.empty() ? "initial pose" : search.termination},
                      {"views", views_used},
                      {"view_foreground", view_foreground},
                      {"lost_views", lost},
                      {"ms",
                       {{"observe", observe_ms},
                        {"render", render_ms},
                        {"search", search_ms},
                        {"appearance", appearance_ms},
                        {"total", total_ms}}}};
  if (!search.details.empty()) j["search"] = search.details;   // the optimiser's own report (levels, layers, ...)
  // The search's best score and the truth's, both against the appearance model before this
  // frame's update (`score` is after it).
  if (truth)
    j["truth"] = {{"score", truth->total},
                  {"search_score", search.best_score},
                  {"terms", terms_json(*truth)},
                  {"estimate_terms", terms_json(*truth_estimate)}};
  return j;
}

Tracker::Tracker(InitialPose init, std::vector<Camera> cameras, const TrackerOptions& options)
    : init_(std::move(init)), options_(options) {
  options_.validate();
  if (cameras.empty()) throw Error("track: no views");
  const Skeleton& skeleton = init_.skeleton.skeleton;
  mapping_body_ = body_ = build_body_model(skeleton, options_.body);
  pose_ = roberts22_pose_space(body_, init_.frame);
  if (options_.root_pivot > 0.0) {
    const int torso = body_.find("torso");
    if (torso < 0) throw Error("track: --root-pivot needs a body with a part named 'torso'");
    set_root_pivot(pose_, skeleton, body_, torso, options_.root_pivot, init_.frame);
  }
  space_ = roberts_search_space(pose_, skeleton, body_);
  std::vector<double> x(static_cast<std::size_t>(space_.dims));
  pose_.from_frame(init_.frame, x);
  for (int d = 0; d < space_.dims; ++d)
    if (x[d] < space_.lower[d] || x[d] > space_.upper[d])
      throw Error(fmt::format("{}: {} = {} of the initial pose is outside its limits [{}, {}]", init_.source,
                              space_.names[d], x[d], space_.lower[d], space_.upper[d]));
  likelihood_ = options_.config.empty() ? LikelihoodConfig{} : load_likelihood_config(options_.config);
  appearance_ = AppearanceModel(likelihood_.appearance);

  RendererOptions ro;
  ro.backend = options_.backend;
  ro.validation = options_.validation;
  renderer_ = make_renderer(ro);

  ObserverOptions oo;
  oo.work_size = options_.work_size;
  oo.scale = options_.scale;
  oo.foreground_at_input = options_.foreground_at_input;
  oo.background.threshold = options_.foreground_threshold;
  oo.edges = likelihood_.edge_weight > 0.0;
  for (const Camera& camera : cameras) {
    observers_.push_back(std::make_unique<ViewObserver>(camera, oo));
    views_.push_back(observers_.back()->camera());
  }
  if (const cv::Size coarse = options_.coarse_work_size; coarse.width > 0) {
    if (options_.optimizer != "c2f")
      throw Error(fmt::format("track: --coarse-work-size is for c2f only (the optimizer is {})", options_.optimizer));
    if (likelihood_.edge_weight > 0.0) throw Error("track: --coarse-work-size does not support the edge cue (edge_weight > 0)");
    const Camera& work = views_.front();
    if (coarse.width > work.width || coarse.height > work.height)
      throw Error(fmt::format("track: --coarse-work-size {}x{} is larger than the working size {}x{}", coarse.width,
                              coarse.height, work.width, work.height));
    for (const Camera& view : views_) coarse_.emplace_back(view, options_.coarse_work_size);
  }
  set_shape({});

  nlohmann::json opt = options_.optimizer_options;
  if (options_.hypotheses > 0) opt["particles"] = options_.hypotheses;
  std::shared_ptr<const MotionPrior> prior;
  if (!options_.prior.empty()) prior = make_pca_prior(read_pca_prior(options_.prior), space_);
  optimizer_ = make_optimizer(options_.optimizer, opt, prior);
  // The particles are the batch a particle search renders at once: refused before it allocates
  // when they cannot fit (make_optimizer has capped their count).
  if (const auto particles = opt.find("particles"); particles != opt.end() && particles->is_number_integer())
    check_memory(fmt::format("track: a batch of {} hypotheses x {} views", particles->dump(), views_.size()),
                 batch_bytes(particles->get<double>(), static_cast<int>(views_.size()), static_cast<int>(body_.parts.size()),
                             static_cast<int>(skeleton.joints.size()), skeleton.channel_count,
                             static_cast<int>(body_.parts.size())));
  state_ = initial_track_state(x, options_.seed);
}

Tracker::~Tracker() = default;

std::string Tracker::device() const { return renderer_->device(); }

void Tracker::initialise_background(const std::vector<std::vector<cv::Mat>>& frames, BackgroundInit mode) {
  if (frames.size() != observers_.size())
    throw Error(fmt::format("track: background frames for {} views, the tracker has {}", frames.size(), observers_.size()));
  for (std::size_t v = 0; v < observers_.size(); ++v) initialise_background(static_cast<int>(v), frames[v], mode);
}

void Tracker::initialise_background(int view, std::span<const cv::Mat> frames, BackgroundInit mode) {
  if (view < 0 || view >= static_cast<int>(observers_.size()))
    throw Error(fmt::format("track: background frames for view {}, the tracker has {}", view + 1, observers_.size()));
  observers_[static_cast<std::size_t>(view)]->initialise_background(frames, mode);
  median_start_ = mode == BackgroundInit::Median;
}

std::string Tracker::median_hint() const {
  return median_start_ ? fmt::format(" ({})", k_median_start_reason) : std::string();
}

void Tracker::observe(std::span<const cv::Mat> frames, FrameRecord& record) {
  if (frames.size() != observers_.size())
    throw Error(fmt::format("track: {} frames for {} views", frames.size(), observers_.size()));
  const auto start = Clock::now();
  observations_.clear();
  for (std::size_t v = 0; v < observers_.size(); ++v) {
    observers_[v]->observe(frames[v]);
    observations_.push_back(observers_[v]->view());
    if (!coarse_.empty()) coarse_[v].update(*observers_[v]);
  }
  record.observe_ms = ms_since(start);
}

std::vector<double> Tracker::view_foreground(std::span<const double> channels) {
  const std::vector<cv::Mat> silhouettes = labels(channels);
  std::vector<double> seen;
  for (std::size_t v = 0; v < silhouettes.size(); ++v) {
    const cv::Mat fg(observations_[v].height, observations_[v].width, CV_8U,
                     const_cast<std::uint8_t*>(observations_[v].foreground.data()));
    const cv::Mat model = silhouettes[v] != 0;
    seen.push_back(cv::countNonZero(model) == 0 ? 0.0 : cv::mean(fg, model)[0] / 255.0);
  }
  return seen;
}

void Tracker::select_views(std::span<const double> channels, FrameRecord& record) {
  record.view_foreground = view_foreground(channels);
  active_views_.clear();
  active_observations_.clear();
  active_coarse_views_.clear();
  active_coarse_observations_.clear();
  for (std::size_t v = 0; v < views_.size(); ++v) {
    if (record.view_foreground[v] < options_.lost_view_foreground) {
      record.lost_views.push_back(static_cast<int>(v));
      continue;
    }
    active_views_.push_back(views_[v]);
    active_observations_.push_back(observations_[v]);
    if (!coarse_.empty()) {
      active_coarse_views_.push_back(coarse_[v].camera());
      active_coarse_observations_.push_back(coarse_[v].view());
    }
  }
  record.views_used = static_cast<int>(active_views_.size());
}

FrameRecord Tracker::track(std::span<const cv::Mat> frames, int index, std::span<const double> truth) {
  const auto start = Clock::now();
  FrameRecord record;
  record.frame = index;
  observe(frames, record);
  const Skeleton& skeleton = init_.skeleton.skeleton;
  const auto C = static_cast<std::size_t>(skeleton.channel_count);
  const auto n = static_cast<std::size_t>(space_.dims);

  if (!started_) {
    // A view the given pose does not project into, or whose foreground does not hold the person
    // there, could never be tracked in (a view that loses the person later is left out instead).
    const std::vector<cv::Mat> silhouettes = labels(init_.frame);
    for (std::size_t v = 0; v < silhouettes.size(); ++v)
      if (cv::countNonZero(silhouettes[v]) == 0)
        throw Error(fmt::format("{}: the initial pose is not in view of camera {} ('{}')", init_.source, v + 1,
                                views_[v].name));
    select_views(init_.frame, record);
    if (!record.lost_views.empty()) {
      const auto v = static_cast<std::size_t>(record.lost_views.front());
      throw Error(fmt::format("{}: the person is not visible in camera {} ('{}') at the initial pose: mean foreground "
                              "{:.3f} under the model, below {}{}",
                              init_.source, v + 1, views_[v].name, record.view_foreground[v], options_.lost_view_foreground,
                              median_hint()));
    }
    // The given pose is this frame's estimate: the body's shape is fitted at it, then the
    // appearance model starts from it.
    const auto a = Clock::now();
    if (options_.fit_shape) {
      shape_fit_ = fit_shape(*renderer_, skeleton, mapping_body_, init_.frame, views_, observations_, options_.shape_fit);
      set_shape(shape_fit_.shape);
    }
    try {
      appearance_.initialise(*renderer_, skeleton, body_, init_.frame, views_, observations_);
    } catch (const Error& e) {
      throw Error(std::string(e.what()) + median_hint());
    }
    record.appearance_ms = ms_since(a);
    started_ = true;
  } else {
    // Views where the last estimate finds no person (occluded, out of view) sit this frame out.
    std::vector<double> last(C);
    pose_.to_frame(state_.estimate, last);
    select_views(last, record);
    if (active_views_.empty())
      throw Error(fmt::format("track: frame {}: the person is lost in every view (mean foreground under the model "
                              "below {} in all {})",
                              index, options_.lost_view_foreground, views_.size()));
    scorer_->set_frame(active_views_, active_observations_, appearance_);
    if (options_.search_from_truth) {
      if (truth.empty()) throw Error(fmt::format("track: frame {}: search_from_truth needs the frame's true pose", index));
      std::vector<double> from(n);
      pose_.from_frame(truth, from);
      space_.clamp(from);
      state_.previous = from;   // no velocity: the prediction is the truth
      state_.estimate = std::move(from);
    }
    double render_ms = 0.0;
    const auto objective_of = [&](Scorer& scorer) -> BatchObjective {
      return [&](std::span<const double> params, std::span<double> out) {
        frames_scratch_.resize(out.size() * C);
        for (std::size_t i = 0; i < out.size(); ++i)
          pose_.to_frame(params.subspan(i * n, n), std::span<double>(frames_scratch_).subspan(i * C, C));
        scorer.score(frames_scratch_, out);
        render_ms += scorer.times().render_ms;
      };
    };
    const BatchObjective objective = objective_of(*scorer_);
    if (coarse_scorer_) {
      coarse_scorer_->set_frame(active_coarse_views_, active_coarse_observations_, appearance_);
      record.search = optimizer_->step_with_coarse(space_, objective, objective_of(*coarse_scorer_), state_);
    } else {
      record.search = optimizer_->step(space_, objective, state_);
    }
    record.render_ms = render_ms;
    record.search_ms = record.search.host_ms;
    std::vector<double> best(C);
    pose_.to_frame(state_.estimate, best);
    if (!truth.empty()) {
      record.truth = score_pose(truth);
      record.truth_estimate = score_pose(best);
    }
    const auto a = Clock::now();
    appearance_.update(*renderer_, skeleton, body_, best, active_views_, active_observations_);
    record.appearance_ms = ms_since(a);
  }
  finish(state_.estimate, record);
  record.total_ms = ms_since(start);
  return record;
}

FrameRecord Tracker::predict(int index) {
  if (!started_) throw Error(fmt::format("frame {}: the first tracked frame cannot be predicted", index));
  const auto start = Clock::now();
  FrameRecord record;
  record.frame = index;
  std::vector<double> next = state_.estimate;
  for (std::size_t d = 0; d < next.size(); ++d) next[d] += state_.estimate[d] - state_.previous[d];
  space_.clamp(next);
  state_.previous = std::exchange(state_.estimate, std::move(next));
  ++state_.frame;
  record.search.optimizer = "predict";
  record.search.termination = "predicted (corrupt frame)";
  finish(state_.estimate, record);
  record.total_ms = ms_since(start);
  return record;
}

void Tracker::finish(std::span<const double> params, FrameRecord& record) {
  const Skeleton& skeleton = init_.skeleton.skeleton;
  record.dofs.assign(params.begin(), params.end());
  record.channels.resize(static_cast<std::size_t>(skeleton.channel_count));
  pose_.to_frame(params, record.channels);
  // The mapping's markers: a fitted head length must not move the head-top marker, which eval
  // (and synth's truth) define on the mapping's head.
  record.markers = humaneva_markers(skeleton, mapping_body_, record.channels);
  record.terms = score_pose(record.channels);
}

void Tracker::set_shape(std::vector<PartShape> shape) {
  body_ = shape.empty() ? mapping_body_ : shaped_body(mapping_body_, shape);
  // The scorer's collision capsules come from the radii. The search space keeps the mapping's
  // steps: they are the search's units, not the model's.
  scorer_ = std::make_unique<Scorer>(*renderer_, init_.skeleton.skeleton, body_, likelihood_, &pose_);
  if (!coarse_.empty())
    coarse_scorer_ = std::make_unique<Scorer>(*renderer_, init_.skeleton.skeleton, body_, likelihood_, &pose_);
  shape_fit_.shape = std::move(shape);
}

CueTerms Tracker::score_pose(std::span<const double> channels) {
  scorer_->set_frame(active_views_, active_observations_, appearance_);
  std::vector<CueTerms> terms;
  double ll = 0.0;
  scorer_->score(channels, std::span<double>(&ll, 1), &terms);
  return terms[0];
}

std::vector<cv::Mat> Tracker::labels(std::span<const double> channels) {
  BatchResult result;
  renderer_->render(label_request(init_.skeleton.skeleton, body_, channels, views_), result);
  std::vector<cv::Mat> out;
  for (std::size_t v = 0; v < views_.size(); ++v)
    out.push_back(cv::Mat(views_[v].height, views_[v].width, CV_32S,
                          const_cast<std::uint32_t*>(result.labels.data() + result.image_offsets[v]))
                      .clone());
  return out;
}

nlohmann::json Tracker::state(bool backgrounds) const {
  // The models are JSON binary values, which a checkpoint stores as raw blobs: no text
  // conversion or escaping of megabytes. Moved in, not copied (an initializer list copies).
  nlohmann::json out = {{"started", started_}, {"track", state_.to_json()}, {"appearance", ""}};
  if (started_) {
    const std::string text = storage_text([&](cv::FileStorage& fs) { appearance_.write(fs, "appearance"); });
    out["appearance"] = nlohmann::json::binary(std::vector<std::uint8_t>(text.begin(), text.end()));
  }
  nlohmann::json models = nlohmann::json::array();
  for (const auto& o : observers_)
    if (backgrounds) models.push_back(nlohmann::json::binary(o->state_bytes()));
  out["backgrounds"] = std::move(models);
  nlohmann::json shape = nlohmann::json::array();   // per part: radius x, y, length, shift x, y, z
  for (const PartShape& s : shape_fit_.shape) shape.push_back({s.radius.x, s.radius.y, s.length, s.shift.x, s.shift.y, s.shift.z});
  out["shape"] = std::move(shape);
  return out;
}

void Tracker::restore(const nlohmann::json& state) {
  if (!state.is_object()) throw Error("tracker state: not a JSON object");
  const auto& backgrounds = key(state, "backgrounds");
  if (!backgrounds.is_array() || backgrounds.size() != observers_.size())
    throw Error(fmt::format("tracker state: 'backgrounds' must hold one model per view ({})", observers_.size()));
  TrackState track = TrackState::from_json(key(state, "track"));
  const bool started = key(state, "started").get<bool>();
  for (std::size_t v = 0; v < observers_.size(); ++v) {
    if (!backgrounds[v].is_binary()) throw Error("tracker state: 'backgrounds' must hold binary values");
    observers_[v]->read_state_bytes(backgrounds[v].get_binary());
  }
  if (started) {
    const auto& appearance = key(state, "appearance");
    if (!appearance.is_binary()) throw Error("tracker state: 'appearance' must be a binary value");
    const std::string text(appearance.get_binary().begin(), appearance.get_binary().end());
    cv::FileStorage fs(text, cv::FileStorage::READ | cv::FileStorage::MEMORY);
    appearance_.read(fs["appearance"]);
  }
  if (const auto it = state.find("shape"); it != state.end() && !it->empty()) {
    if (!it->is_array() || it->size() != body_.parts.size())
      throw Error(fmt::format("tracker state: 'shape' must hold one entry per part ({})", body_.parts.size()));
    std::vector<PartShape> shape;
    for (const auto& s : *it) {
      if (!s.is_array() || s.size() != 6) throw Error("tracker state: 'shape' entries must be [radius x, y, length, shift x, y, z]");
      shape.push_back({{s[0].get<double>(), s[1].get<double>()}, s[2].get<double>(), {s[3].get<double>(), s[4].get<double>(), s[5].get<double>()}});
    }
    set_shape(std::move(shape));
  }
  state_ = std::move(track);
  started_ = started;
}

double mpjpe_mm(std::span<const glm::dvec3> a, std::span<const glm::dvec3> b) {
  if (a.size() != b.size() || a.empty()) throw Error("mpjpe: marker sets of different sizes");
  double sum = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) sum += glm::length(a[i] - b[i]);
  return 1000.0 * sum / static_cast<double>(a.size());
}

}  // namespace hypotrack
