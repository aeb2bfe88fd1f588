#include "hypotrack/track/tracker.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fmt/format.h>
#include <fstream>
#include <limits>
#include <utility>

#include "hypotrack/keypoints/detector.hpp"
#include "hypotrack/render/batch_setup.hpp"
#include "hypotrack/track/options_schema.hpp"
#include "hypotrack/util/error.hpp"
#include "hypotrack/util/limits.hpp"
#include "hypotrack/util/text_file.hpp"

namespace hypotrack {
namespace {

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point start) { return std::chrono::duration<double, std::milli>(Clock::now() - start).count(); }

void check_finite(std::span<const double> frame, const Skeleton& skeleton, const std::string& where) {
  for (const Joint& joint : skeleton.joints)
    for (std::size_t c = 0; c < joint.channels.size(); ++c)
      if (const double v = frame[static_cast<std::size_t>(joint.first_channel) + c]; !std::isfinite(v))
        throw Error(fmt::format("{}: {}.{} of the initial pose is not finite", where, joint.name,
                                channel_name(joint.channels[c])));
      else if (std::abs(v) > kMaxBvhValue)
        throw Error(fmt::format("{}: {}.{} = {} of the initial pose is beyond ±{:g}", where, joint.name,
                                channel_name(joint.channels[c]), v, kMaxBvhValue));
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

// Item `item`'s labels of a render with labels, as an image of its own (CV_32S).
cv::Mat label_image(const BatchResult& result, std::size_t item, const Camera& camera) {
  return cv::Mat(camera.height, camera.width, CV_32S,
                 const_cast<std::uint32_t*>(result.labels.data() + result.image_offsets[item]))
      .clone();
}

}  // namespace

// The tracker's renderer, counting its calls (FrameRecord::renders).
class Tracker::CountingRenderer final : public Renderer {
public:
  explicit CountingRenderer(std::unique_ptr<Renderer> inner) : inner_(std::move(inner)) {}
  std::string_view backend() const override { return inner_->backend(); }
  std::string device() const override { return inner_->device(); }
  void render(const BatchRequest& request, BatchResult& result) override {
    ++calls_;
    inner_->render(request, result);
  }
  std::vector<std::string> validation_messages() const override { return inner_->validation_messages(); }
  long calls() const { return calls_; }

private:
  std::unique_ptr<Renderer> inner_;
  long calls_ = 0;
};

void TrackerOptions::validate() const {
  visit_tracker_options(*this, [](const OptionField& f, const auto& v) { check_option(f, v); });
  if (hypotheses > 0 && optimizer == "c2f")
    throw Error("hypotheses: sets the particles of apf, condensation and pso; c2f's samples follow its options");
  for (const auto& [size, key] : {std::pair{work_size, "work-size"}, std::pair{coarse_work_size, "coarse-work-size"}})
    if (size.width < 0 || size.height < 0 || (size.width == 0) != (size.height == 0))
      throw Error(fmt::format("{}: {}x{} must be positive", key, size.width, size.height));
  if (coarse_work_size.width > 0 && optimizer != "c2f")
    throw Error(fmt::format("coarse-work-size: for c2f only (the optimizer is {})", optimizer));
  try {
    BackgroundOptions model;
    model.threshold = foreground_threshold_used();
    model.validate();
  } catch (const Error& e) {
    throw Error(fmt::format("foreground-threshold: {}: {}", foreground_threshold_used(), e.what()));
  }
  if (empty_frames > 0 && !background.empty()) throw Error("empty-frames: give empty-frames or background (the empty scene), not both");
  if (!optimizer_options.is_object()) throw Error("optimizer-options: must be a JSON object");
  if (fits_shape()) shape_fit.validate();
}

double TrackerOptions::foreground_threshold_used() const {
  return foreground_threshold.value_or(background.empty() ? BackgroundOptions{}.threshold : k_scene_foreground_threshold);
}

ObserverOptions TrackerOptions::observer_options(const LikelihoodConfig& likelihood) const {
  ObserverOptions oo;
  oo.work_size = work_size;
  oo.scale = scale;
  oo.foreground_at_input = foreground_at == "input";
  oo.background.threshold = foreground_threshold_used();
  oo.edges = likelihood.edge_weight > 0.0;
  return oo;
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
  const std::string text = read_text_file(pose_json, text_kind::kPose);
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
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
      const double given = value.get<double>();
      const double v = d->angular ? wrap_into_limits(given, d->lower, d->upper) : given;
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
          {"keypoint", t.keypoint},
          {"limits", t.limits},
          {"stabiliser", t.stabiliser},
          {"collision", t.collision},
          {"p_dynamic", t.p_dynamic},
          {"p_background", t.p_background},
          {"keypoint_cost", t.keypoint_cost},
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
  nlohmann::json lost_names = nlohmann::json::array();
  for (int v : lost_views) lost_names.push_back(fmt::format("cam{}", v + 1));
  nlohmann::json j = {{"frame", frame},
                      {"dofs", dof},
                      {"markers", marker},
                      {"score", scored ? nlohmann::json(terms.total) : nlohmann::json()},
                      {"terms", scored ? terms_json(terms) : nlohmann::json()},
                      {"hypotheses", search.evaluations},
                      {"rendered_hypotheses", rendered_hypotheses},
                      {"batches", search.batches},
                      {"renders", renders},
                      {"termination", search.optimizer.empty() ? "initial pose" : search.termination},
                      {"views", views_used},
                      {"view_foreground", view_foreground},
                      {"lost_views", lost_names},
                      {"ms",
                       {{"observe", observe_ms},
                        {"render", render_ms},
                        {"search", search_ms},
                        {"appearance", appearance_ms},
                        {"total", total_ms}}}};
  if (!search.details.empty()) j["search"] = search.details;   // the optimiser's own report (levels, layers, ...)
  j["keypoint_residual"] = keypoint_residual >= 0 ? nlohmann::json(keypoint_residual) : nlohmann::json();
  if (lost) j["lost"] = true;
  if (reinit) j["reinit"] = true;
  // The truth's score and the search's best, against the appearance model the search used (as `score`).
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
    if (torso < 0) throw Error("root-pivot: needs a body with a part named 'torso'");
    set_root_pivot(pose_, skeleton, body_, torso, options_.root_pivot, init_.frame);
  }
  space_ = roberts_search_space(pose_, skeleton, body_);
  std::vector<double> x(static_cast<std::size_t>(space_.dims));
  pose_.from_frame(init_.frame, x);
  for (int d = 0; d < space_.dims; ++d) {
    // A value a rounding error outside is at the limit: a hinge read back from channels written
    // to six decimals (init's skeleton.bvh) lands up to about 1e-6 off.
    constexpr double k_rounding = 1e-4;
    if (x[d] < space_.lower[d] && x[d] > space_.lower[d] - k_rounding) x[d] = space_.lower[d];
    if (x[d] > space_.upper[d] && x[d] < space_.upper[d] + k_rounding) x[d] = space_.upper[d];
    if (x[d] < space_.lower[d] || x[d] > space_.upper[d])
      throw Error(fmt::format("{}: {} = {} of the initial pose is outside its limits [{}, {}]", init_.source,
                              space_.names[d], x[d], space_.lower[d], space_.upper[d]));
  }
  likelihood_ = options_.config.empty() ? LikelihoodConfig{} : load_likelihood_config(options_.config);
  appearance_ = AppearanceModel(likelihood_.appearance);

  RendererOptions ro;
  ro.backend = options_.backend;
  ro.validation = options_.validation;
  ro.faults = options_.faults;
  renderer_ = std::make_unique<CountingRenderer>(make_renderer(ro));

  const ObserverOptions oo = options_.observer_options(likelihood_);
  for (const Camera& camera : cameras) {
    TrackedView view;
    view.observer = std::make_unique<ViewObserver>(camera, oo);
    view.camera = view.observer->camera();
    views_.push_back(std::move(view));
  }
  cv::Size coarse = options_.coarse_work_size;
  if (coarse.width == 0 && options_.coarse_work_fraction > 0.0 && options_.optimizer == "c2f" && likelihood_.edge_weight == 0.0) {
    const Camera& work = views_.front().camera;
    const cv::Size scaled{static_cast<int>(std::lround(options_.coarse_work_fraction * work.width)),
                          static_cast<int>(std::lround(options_.coarse_work_fraction * work.height))};
    if (scaled.area() >= TrackerOptions::k_min_coarse_pixels && scaled != cv::Size(work.width, work.height)) coarse = scaled;
  }
  options_.coarse_work_size = coarse;
  if (coarse.width > 0) {
    if (likelihood_.edge_weight > 0.0) throw Error("coarse-work-size: does not support the edge cue (edge_weight > 0)");
    const Camera& work = views_.front().camera;
    if (coarse.width > work.width || coarse.height > work.height)
      throw Error(fmt::format("coarse-work-size: {}x{} is larger than the working size {}x{}", coarse.width,
                              coarse.height, work.width, work.height));
    for (TrackedView& view : views_) view.coarse.emplace(view.camera, coarse);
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
  if (frames.size() != views_.size())
    throw Error(fmt::format("track: background frames for {} views, the tracker has {}", frames.size(), views_.size()));
  for (std::size_t v = 0; v < views_.size(); ++v) initialise_background(static_cast<int>(v), frames[v], mode);
}

void Tracker::initialise_background(int view, std::span<const cv::Mat> frames, BackgroundInit mode, std::span<const cv::Mat> person) {
  if (view < 0 || view >= static_cast<int>(views_.size()))
    throw Error(fmt::format("track: background frames for view {}, the tracker has {}", view + 1, views_.size()));
  views_[static_cast<std::size_t>(view)].observer->initialise_background(frames, mode, person);
  median_start_ = mode == BackgroundInit::Median;
}

std::string Tracker::median_hint() const {
  return median_start_ ? fmt::format(" ({})", k_median_start_reason) : std::string();
}

void Tracker::observe(std::span<const cv::Mat> frames, FrameRecord& record) {
  if (frames.size() != views_.size())
    throw Error(fmt::format("track: {} frames for {} views", frames.size(), views_.size()));
  const auto start = Clock::now();
  for (std::size_t v = 0; v < views_.size(); ++v) {
    TrackedView& view = views_[v];
    view.observer->observe(frames[v]);
    view.observation = view.observer->view();
    if (view.coarse) view.coarse->update(*view.observer);
  }
  record.observe_ms = ms_since(start);
}

void Tracker::select_views(FrameRecord& record) {
  for (std::size_t v = 0; v < views_.size(); ++v) {
    TrackedView& view = views_[v];
    const ViewObservation& obs = view.observation;
    const cv::Mat fg(obs.height, obs.width, CV_8U, const_cast<std::uint8_t*>(obs.foreground.data()));
    // Over the pixels whose background is known: where the person never left, p_f says nothing,
    // and a model mostly there counts as seen (the keypoints' test still applies).
    const cv::Mat model = view.estimate_labels != 0;
    const cv::Mat known = model & (view.observer->unknown_at_work() == 0);
    const int model_pixels = cv::countNonZero(model), known_pixels = cv::countNonZero(known);
    const double seen = model_pixels == 0                 ? 0.0
                        : 2 * known_pixels < model_pixels ? 1.0
                                                          : cv::mean(fg, known)[0] / 255.0;
    record.view_foreground.push_back(seen);
    view.active = seen >= options_.lost_view_foreground;
    if (!view.active) record.lost_views.push_back(static_cast<int>(v));
  }
  scorer_targeted_ = false;   // its spans are into the arrays rebuilt here
  cameras_.clear();
  observations_.clear();
  order_.clear();
  coarse_cameras_.clear();
  coarse_observations_.clear();
  for (const bool active : {true, false})
    for (std::size_t v = 0; v < views_.size(); ++v) {
      const TrackedView& view = views_[v];
      if (view.active != active) continue;
      cameras_.push_back(view.camera);
      observations_.push_back(view.observation);
      order_.push_back(v);
      if (active && view.coarse) {
        coarse_cameras_.push_back(view.coarse->camera());
        coarse_observations_.push_back(view.coarse->view());
      }
    }
  active_count_ = views_.size() - record.lost_views.size();
  record.views_used = static_cast<int>(active_count_);
}

void Tracker::target_scorer() {
  scorer_->set_frame(active_cameras(), active_observations(), appearance_);
  active_keypoints_.clear();
  if (!given_keypoints_.empty()) {
    for (std::size_t k = 0; k < active_count_; ++k) active_keypoints_.push_back(view_keypoints_[order_[k]]);
    scorer_->set_keypoints(keypoint_model_, active_keypoints_);
  }
  scorer_targeted_ = true;
}

void Tracker::set_keypoints(std::span<const KeypointFrame> per_view) {
  if (per_view.size() != views_.size())
    throw Error(fmt::format("track: keypoints for {} views, the tracker has {}", per_view.size(), views_.size()));
  if (!keypoint_model_ok_)
    throw Error(fmt::format("keypoints: body model '{}' lacks the parts its keypoints are fixed to (docs/keypoints.md)",
                            body_.family));
  given_keypoints_.assign(per_view.begin(), per_view.end());
}

KeypointSet Tracker::projected_keypoints(int view) const {
  if (!keypoint_model_ok_)
    throw Error(fmt::format("keypoints: body model '{}' lacks the parts its keypoints are fixed to (docs/keypoints.md)",
                            body_.family));
  const Skeleton& skeleton = init_.skeleton.skeleton;
  std::vector<double> channels(static_cast<std::size_t>(skeleton.channel_count));
  pose_.to_frame(state_.estimate, channels);
  const Camera& camera = views_.at(static_cast<std::size_t>(view)).observer->calibrated_camera();
  return project_keypoints(camera, model_keypoints(skeleton, body_, keypoint_model_, channels));
}

std::vector<KeypointSet> detect_about_estimate(KeypointDetector& detector, const Tracker& tracker, std::span<const cv::Mat> frames) {
  std::vector<std::optional<CropSquare>> crops;
  for (std::size_t v = 0; v < frames.size(); ++v)
    crops.push_back(crop_from_keypoints(tracker.projected_keypoints(static_cast<int>(v)), frames[v].size()));
  return detector.detect(frames, crops);
}

void Tracker::refit_keypoints() {
  std::vector<glm::dmat4> parts(body_.parts.size());
  body_.part_transforms(init_.skeleton.skeleton, init_.frame, parts);
  std::vector<Camera> cameras;
  std::vector<KeypointSet> detections;
  for (std::size_t v = 0; v < views_.size(); ++v)
    if (view_keypoints_[v].person_height > 0) {
      cameras.push_back(views_[v].camera);
      detections.push_back(view_keypoints_[v].points);
    }
  if (cameras.empty()) return;
  KeypointFitOptions options;
  options.min_confidence = likelihood_.keypoint_min_confidence;
  // Weak: a few pixels of agreement in any view outweigh it, but it holds what one view cannot
  // see (the offset along its ray).
  options.prior = 2000.0;
  keypoint_model_ = fit_keypoint_model(keypoint_model_, std::span(&parts, 1), cameras, std::span(&detections, 1), options);
}

void Tracker::prepare_keypoints() {
  view_keypoints_.assign(views_.size(), ViewKeypoints{});
  chosen_keypoints_.assign(views_.size(), ViewKeypoints{});
  if (given_keypoints_.empty()) return;
  const Skeleton& skeleton = init_.skeleton.skeleton;
  std::vector<double> channels(static_cast<std::size_t>(skeleton.channel_count));
  pose_.to_frame(state_.estimate, channels);
  const auto model = model_keypoints(skeleton, body_, keypoint_model_, channels);
  const glm::dvec3 pelvis = 0.5 * (model[11] + model[12]);
  const double min_confidence = likelihood_.keypoint_min_confidence;
  for (std::size_t v = 0; v < views_.size(); ++v) {
    const Camera& camera = views_[v].camera;
    const double depth = camera.to_camera(pelvis).z;
    if (!camera.orthographic && depth <= 0.0) continue;   // the estimate is behind this camera
    // The person among the detections whose keypoints lie nearest the estimate's.
    double best = std::numeric_limits<double>::infinity();
    for (const KeypointSet& person : given_keypoints_[v].people) {
      const KeypointSet working = keypoints_in_working_pixels(person, views_[v].observer->calibrated_camera(), camera);
      double sum = 0.0;
      int count = 0;
      for (int k = 0; k < kCocoKeypointCount; ++k) {
        const Keypoint2D& d = working[static_cast<std::size_t>(k)];
        if (d.confidence < min_confidence) continue;
        sum += glm::length(camera.project(model[static_cast<std::size_t>(k)]) - glm::dvec2(d.x + 0.5, d.y + 0.5));
        ++count;
      }
      if (count == 0 || sum / count >= best) continue;
      best = sum / count;
      view_keypoints_[v] = {working, keypoint_height_m_ * camera.fy / (camera.orthographic ? 1.0 : depth)};
    }
    chosen_keypoints_[v] = view_keypoints_[v];
    // A keypoint far from where the estimate puts it is another person's or a lost one: left
    // out, or the search would reach for it (the swap of a limb pair is allowed for).
    ViewKeypoints& chosen = view_keypoints_[v];
    const double gate = likelihood_.keypoint_gate * chosen.person_height;
    for (int k = 0; k < kCocoKeypointCount; ++k) {
      Keypoint2D& d = chosen.points[static_cast<std::size_t>(k)];
      const glm::dvec2 at(d.x + 0.5, d.y + 0.5);
      const double own = glm::length(camera.project(model[static_cast<std::size_t>(k)]) - at);
      const double mirror = glm::length(camera.project(model[static_cast<std::size_t>(coco_mirror(k))]) - at);
      if (std::min(own, mirror) > gate) d.confidence = 0.0f;
    }
  }
}

double Tracker::keypoint_residual(std::span<const double> channels) const {
  if (!keypoint_model_ok_) return -1.0;
  const auto model = model_keypoints(init_.skeleton.skeleton, body_, keypoint_model_, channels);
  std::vector<double> per_view;
  const glm::dvec3 pelvis = 0.5 * (model[11] + model[12]);
  for (std::size_t v = 0; v < views_.size() && v < chosen_keypoints_.size(); ++v) {
    const Camera& camera = views_[v].camera;
    if (!camera.orthographic && camera.to_camera(pelvis).z <= 0.0) continue;   // behind this camera: no evidence
    const ViewKeypoints& seen = chosen_keypoints_[v];
    std::vector<double> distances;
    for (int k = 0; k < kCocoKeypointCount; ++k) {
      const Keypoint2D& d = seen.points[static_cast<std::size_t>(k)];
      if (d.confidence < likelihood_.keypoint_min_confidence) continue;
      const glm::dvec2 at(d.x + 0.5, d.y + 0.5);
      distances.push_back(std::min(glm::length(camera.project(model[static_cast<std::size_t>(k)]) - at),
                                   glm::length(camera.project(model[static_cast<std::size_t>(coco_mirror(k))]) - at)) /
                          seen.person_height);
    }
    // No person, or fewer than five confident keypoints: the detector does not see one there.
    if (seen.person_height <= 0 || distances.size() < 5) {
      per_view.push_back(std::numeric_limits<double>::infinity());
      continue;
    }
    std::nth_element(distances.begin(), distances.begin() + distances.size() / 2, distances.end());
    per_view.push_back(distances[distances.size() / 2]);
  }
  if (per_view.empty()) return -1.0;
  // The lower median: lost only where most views disagree.
  const auto mid = per_view.begin() + (per_view.size() - 1) / 2;
  std::nth_element(per_view.begin(), mid, per_view.end());
  return *mid;
}

void Tracker::restart(std::span<const double> channels) {
  if (static_cast<int>(channels.size()) != init_.skeleton.skeleton.channel_count)
    throw Error(fmt::format("track: a restart pose of {} channels, the skeleton has {}", channels.size(),
                            init_.skeleton.skeleton.channel_count));
  std::vector<double> x(static_cast<std::size_t>(space_.dims));
  pose_.from_frame(channels, x);
  space_.clamp(x);
  state_.previous = x;
  state_.estimate = std::move(x);
  state_.particles.clear();   // a particle filter starts again about the new pose
  state_.particles_previous.clear();
  state_.weights.clear();
  // The next frame's views are chosen by where this pose puts the person.
  const BatchResult& rendered = render_labels(channels);
  for (std::size_t v = 0; v < views_.size(); ++v) views_[v].estimate_labels = label_image(rendered, v, views_[v].camera);
}

void Tracker::render_estimate(std::span<const double> channels, FrameRecord& record) {
  require_scorer_frame();
  record.terms = scorer_->score_with_labels(channels, std::span(cameras_).subspan(active_count_),
                                            std::span(observations_).subspan(active_count_));
  const BatchResult& result = scorer_->last_result();
  record.labels.resize(views_.size());
  for (std::size_t k = 0; k < order_.size(); ++k) {
    const std::size_t v = order_[k];
    record.labels[v] = views_[v].estimate_labels = label_image(result, k, cameras_[k]);
  }
}

FrameRecord Tracker::track(std::span<const cv::Mat> frames, int index, std::span<const double> truth) {
  const auto start = Clock::now();
  const long calls = renderer_->calls();
  long search_calls = 0;   // the optimiser's and the shape fit's, which FrameRecord::renders leaves out
  FrameRecord record;
  record.frame = index;
  observe(frames, record);
  const Skeleton& skeleton = init_.skeleton.skeleton;
  const auto C = static_cast<std::size_t>(skeleton.channel_count);
  const auto n = static_cast<std::size_t>(space_.dims);

  const bool search = started_;   // the first frame reports the given pose
  if (!started_) {
    // A view the given pose does not project into, or whose foreground does not hold the person
    // there, could never be tracked in (a view that loses the person later is left out instead).
    const BatchResult& given = render_labels(init_.frame);
    for (std::size_t v = 0; v < views_.size(); ++v) {
      views_[v].estimate_labels = label_image(given, v, views_[v].camera);
      if (cv::countNonZero(views_[v].estimate_labels) == 0)
        throw Error(fmt::format("{}: the initial pose is not in view of camera {} ('{}')", init_.source, v + 1,
                                views_[v].camera.name));
    }
    select_views(record);
    if (!record.lost_views.empty()) {
      const auto v = static_cast<std::size_t>(record.lost_views.front());
      throw Error(fmt::format("{}: the person is not visible in camera {} ('{}') at the initial pose: mean foreground "
                              "{:.3f} under the model, below {}{}",
                              init_.source, v + 1, views_[v].camera.name, record.view_foreground[v],
                              options_.lost_view_foreground, median_hint()));
    }
    // The given pose is this frame's estimate: the body's shape is fitted at it, then the
    // appearance model starts from it. Every view is active, in order.
    const auto a = Clock::now();
    if (options_.fits_shape()) {
      const long before = renderer_->calls();
      shape_fit_ = fit_shape(*renderer_, skeleton, mapping_body_, init_.frame, cameras_, observations_, options_.shape_fit);
      search_calls += renderer_->calls() - before;
      set_shape(shape_fit_.shape);
    }
    try {
      if (options_.fit_shape)
        appearance_.initialise(*renderer_, skeleton, body_, init_.frame, cameras_, observations_);
      else   // the given pose's labels are of this body
        appearance_.initialise(body_, labelled_views(given, observations_));
    } catch (const Error& e) {
      throw Error(std::string(e.what()) + median_hint());
    }
    record.appearance_ms = ms_since(a);
    started_ = true;
    prepare_keypoints();
    if (!given_keypoints_.empty()) refit_keypoints();
    target_scorer();
    finish(state_.estimate, record);
    render_estimate(record.channels, record);
  } else {
    // Views where the last estimate finds no person (occluded, out of view) sit this frame out.
    select_views(record);
    if (active_count_ == 0) {
      // Lost in every view: nothing to search against; the last estimate holds, unscored.
      state_.previous = state_.estimate;
      ++state_.frame;
      record.lost = true;
      record.scored = false;
      record.search.optimizer = "lost";
      record.search.termination = "lost: no view shows the person at the last estimate";
      finish(state_.estimate, record);
      const BatchResult& rendered = render_labels(record.channels);
      record.labels.resize(views_.size());
      for (std::size_t v = 0; v < views_.size(); ++v)
        record.labels[v] = views_[v].estimate_labels = label_image(rendered, v, views_[v].camera);
      given_keypoints_.clear();
      record.renders = static_cast<int>(renderer_->calls() - calls);
      record.total_ms = ms_since(start);
      return record;
    }
    prepare_keypoints();
    target_scorer();
  }
  if (search) {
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
    const long before = renderer_->calls();
    const auto rendered_by = [&] {
      return scorer_->hypotheses_rendered() + (coarse_scorer_ ? coarse_scorer_->hypotheses_rendered() : 0);
    };
    const std::uint64_t rendered_before = rendered_by();
    if (coarse_scorer_) {
      coarse_scorer_->set_frame(coarse_cameras_, coarse_observations_, appearance_);
      if (!active_keypoints_.empty()) {
        // The same detections at the coarse size: pixel centres scale about the image's corner.
        coarse_keypoints_ = active_keypoints_;
        for (std::size_t k = 0; k < coarse_keypoints_.size(); ++k) {
          const double scale = coarse_cameras_[k].fx / cameras_[k].fx;
          for (Keypoint2D& d : coarse_keypoints_[k].points) {
            d.x = static_cast<float>((d.x + 0.5) * scale - 0.5);
            d.y = static_cast<float>((d.y + 0.5) * scale - 0.5);
          }
          coarse_keypoints_[k].person_height *= scale;
        }
        coarse_scorer_->set_keypoints(keypoint_model_, coarse_keypoints_);
      }
      record.search = optimizer_->step_with_coarse(space_, objective, objective_of(*coarse_scorer_), state_);
    } else {
      record.search = optimizer_->step(space_, objective, state_);
    }
    search_calls += renderer_->calls() - before;
    record.rendered_hypotheses = static_cast<long long>(rendered_by() - rendered_before);
    record.render_ms = render_ms;
    record.search_ms = record.search.host_ms;
    finish(state_.estimate, record);
    // The lost-track test's keypoints: far from the estimate, the search has followed something
    // else. The estimate before the search holds (no velocity) and the appearance stays.
    if (!given_keypoints_.empty()) record.keypoint_residual = keypoint_residual(record.channels);
    if (record.keypoint_residual > options_.lost_keypoint_residual && !options_.search_from_truth) {
      record.lost = true;
      state_.estimate = state_.previous;
      finish(state_.estimate, record);
    }
    // The truth before the estimate's render, whose labels the appearance update reads; both
    // against the model the search used.
    if (!truth.empty()) record.truth = score_pose(truth);
    render_estimate(record.channels, record);
    if (!truth.empty()) record.truth_estimate = record.terms;
    if (!record.lost) {
      const auto a = Clock::now();
      appearance_.update(body_, labelled_views(scorer_->last_result(), active_observations()));
      record.appearance_ms = ms_since(a);
    }
  }
  given_keypoints_.clear();
  record.renders = static_cast<int>(renderer_->calls() - calls - search_calls);
  record.total_ms = ms_since(start);
  return record;
}

FrameRecord Tracker::predict(int index) {
  if (!started_) throw Error(fmt::format("frame {}: the first tracked frame cannot be predicted", index));
  const auto start = Clock::now();
  const long calls = renderer_->calls();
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
  if (scorer_targeted_) {
    render_estimate(record.channels, record);   // against the last observed frame
  } else {
    record.scored = false;
    const BatchResult& rendered = render_labels(record.channels);
    record.labels.resize(views_.size());
    for (std::size_t v = 0; v < views_.size(); ++v)
      record.labels[v] = views_[v].estimate_labels = label_image(rendered, v, views_[v].camera);
  }
  record.renders = static_cast<int>(renderer_->calls() - calls);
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
}

void Tracker::set_shape(std::vector<PartShape> shape) {
  body_ = shape.empty() ? mapping_body_ : shaped_body(mapping_body_, shape);
  // The scorer's collision capsules come from the radii. The search space keeps the mapping's
  // steps: they are the search's units, not the model's.
  scorer_ = std::make_unique<Scorer>(*renderer_, init_.skeleton.skeleton, body_, likelihood_, &pose_);
  scorer_targeted_ = false;
  if (views_.front().coarse)
    coarse_scorer_ = std::make_unique<Scorer>(*renderer_, init_.skeleton.skeleton, body_, likelihood_, &pose_);
  shape_fit_.shape = std::move(shape);
  // The keypoints follow the parts; a body without the standard parts has none.
  const Skeleton& skeleton = init_.skeleton.skeleton;
  try {
    keypoint_model_ = default_keypoint_model(skeleton, body_, init_.frame);
    const auto rest = model_keypoints(skeleton, body_, keypoint_model_, rest_frame(skeleton));
    keypoint_height_m_ = glm::length(rest[0] - 0.5 * (rest[15] + rest[16]));
    keypoint_model_ok_ = true;
  } catch (const Error&) {
    keypoint_model_ok_ = false;
  }
}

void Tracker::require_scorer_frame() const {
  if (!scorer_targeted_) throw Error("track: no frame observed (since the start or the restore) to score a pose against");
}

CueTerms Tracker::score_pose(std::span<const double> channels) {
  require_scorer_frame();
  std::vector<CueTerms> terms;
  double ll = 0.0;
  scorer_->score(channels, std::span<double>(&ll, 1), &terms);
  return terms[0];
}

const BatchResult& Tracker::render_labels(std::span<const double> channels) {
  std::vector<Camera> cameras;
  for (const TrackedView& view : views_) cameras.push_back(view.camera);
  renderer_->render(label_request(init_.skeleton.skeleton, body_, channels, cameras), labels_);
  return labels_;
}

std::vector<cv::Mat> Tracker::labels(std::span<const double> channels) {
  const BatchResult& result = render_labels(channels);
  std::vector<cv::Mat> out;
  for (std::size_t v = 0; v < views_.size(); ++v) out.push_back(label_image(result, v, views_[v].camera));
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
  for (const TrackedView& view : views_)
    if (backgrounds) models.push_back(nlohmann::json::binary(view.observer->state_bytes()));
  out["backgrounds"] = std::move(models);
  nlohmann::json shape = nlohmann::json::array();   // per part: radius x, y, length, shift x, y, z
  for (const PartShape& s : shape_fit_.shape) shape.push_back({s.radius.x, s.radius.y, s.length, s.shift.x, s.shift.y, s.shift.z});
  out["shape"] = std::move(shape);
  nlohmann::json keypoints = nlohmann::json::array();   // the body's keypoints as refitted on the first frame
  if (keypoint_model_ok_)
    for (const ModelKeypoint& k : keypoint_model_.points) keypoints.push_back({k.offset.x, k.offset.y, k.offset.z});
  out["keypoint_offsets"] = std::move(keypoints);
  return out;
}

void Tracker::restore(const nlohmann::json& state) {
  if (!state.is_object()) throw Error("tracker state: not a JSON object");
  const auto& backgrounds = key(state, "backgrounds");
  if (!backgrounds.is_array() || backgrounds.size() != views_.size())
    throw Error(fmt::format("tracker state: 'backgrounds' must hold one model per view ({})", views_.size()));
  TrackState track = TrackState::from_json(key(state, "track"));
  const bool started = key(state, "started").get<bool>();
  for (std::size_t v = 0; v < views_.size(); ++v) {
    if (!backgrounds[v].is_binary()) throw Error("tracker state: 'backgrounds' must hold binary values");
    views_[v].observer->read_state_bytes(backgrounds[v].get_binary());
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
  if (const auto it = state.find("keypoint_offsets"); it != state.end() && !it->empty()) {
    if (!it->is_array() || it->size() != keypoint_model_.points.size() || !keypoint_model_ok_)
      throw Error(fmt::format("tracker state: 'keypoint_offsets' must hold {} offsets", keypoint_model_.points.size()));
    for (std::size_t k = 0; k < keypoint_model_.points.size(); ++k) {
      const auto& o = (*it)[k];
      if (!o.is_array() || o.size() != 3) throw Error("tracker state: 'keypoint_offsets' entries must be [x, y, z]");
      keypoint_model_.points[k].offset = {o[0].get<double>(), o[1].get<double>(), o[2].get<double>()};
    }
  }
  state_ = std::move(track);
  started_ = started;
  scorer_targeted_ = false;   // no frame observed yet
  given_keypoints_.clear();
  // The next frame's visibility test reads the estimate's labels.
  std::vector<double> channels(static_cast<std::size_t>(init_.skeleton.skeleton.channel_count));
  if (started_) pose_.to_frame(state_.estimate, channels);
  const BatchResult* rendered = started_ ? &render_labels(channels) : nullptr;
  for (std::size_t v = 0; v < views_.size(); ++v)
    views_[v].estimate_labels = rendered != nullptr ? label_image(*rendered, v, views_[v].camera) : cv::Mat();
}

double mpjpe_mm(std::span<const glm::dvec3> a, std::span<const glm::dvec3> b) {
  if (a.size() != b.size() || a.empty()) throw Error("mpjpe: marker sets of different sizes");
  double sum = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) sum += glm::length(a[i] - b[i]);
  return 1000.0 * sum / static_cast<double>(a.size());
}

}  // namespace hypotrack
