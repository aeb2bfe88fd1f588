#pragma once
// The Tracker loop: per sequence it owns the skeleton and body, the pose and search
// spaces, one ViewObserver per view, the appearance model, the Scorer and an Optimizer. Per frame:
// observe every view, set the scorer's frame, hand the optimiser a BatchObjective that maps whole
// batches of parameter vectors to channel frames and scores them in ONE call, then render the
// best pose once (its terms and labels in every view) and update the appearance model (eq. 12)
// from those labels; the overlays and the next frame's visibility test read them too. Everything
// that carries over between frames is one JSON value (state() / restore()), so a checkpointed run
// resumes byte-identically.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <span>
#include <string>
#include <vector>

#include "hypotrack/io/bvh.hpp"
#include "hypotrack/io/frames.hpp"
#include "hypotrack/likelihood/appearance.hpp"
#include "hypotrack/likelihood/config.hpp"
#include "hypotrack/likelihood/scorer.hpp"
#include "hypotrack/observe/observer.hpp"
#include "hypotrack/render/device_faults.hpp"
#include "hypotrack/track/optimizer.hpp"
#include "hypotrack/track/shape_fit.hpp"

namespace hypotrack {

struct TrackerOptions {
  std::string optimizer = "c2f";           // c2f | apf | condensation | pso
  nlohmann::json optimizer_options = nlohmann::json::object();   // the Options fields (optimizer.hpp)
  int hypotheses = 0;                      // > 0: particles of apf / condensation / pso
  cv::Size work_size{0, 0};                // {0, 0}: `scale` × the calibrated size
  // c2f's levels, gradient search and first CMA-ES generations score at a smaller size
  // (CoarseObservation), the last generations at the working size: coarse_work_size when given,
  // else coarse_work_fraction × the working size (0: everything at the working size). The
  // fraction applies only where a coarse stage can run (c2f, no edge cue) and leaves at least
  // k_min_coarse_pixels (smaller, the coarse stages lose the person: a 72×54 coarse image of a
  // 160×120 test walk doubled its error); a given size elsewhere is an error.
  cv::Size coarse_work_size{0, 0};
  double coarse_work_fraction = 0.45;
  static constexpr int k_min_coarse_pixels = 10000;
  double scale = 0.5;
  std::string foreground_at = "work";      // work | input: p_f at the input size, area-averaged (ObserverOptions)
  // Mahalanobis distance at which p_f = ½; unset: the background model's, or with `background`
  // k_scene_foreground_threshold (foreground_threshold_used()).
  std::optional<double> foreground_threshold;
  std::string backend = "auto";            // auto | vulkan | embree
  bool validation = false;                 // Vulkan validation layer (tests)
  DeviceFaults faults;                     // Vulkan faults to simulate (tests; RendererOptions::faults)
  std::filesystem::path config;            // likelihood YAML (docs/likelihood.md); empty: defaults
  std::filesystem::path body;              // body mapping YAML (docs/body_model.md); empty: the family's built-in
  std::filesystem::path prior;             // PCA prior YAML (prior learn); empty: constant velocity
  std::uint64_t seed = 1;
  int background_frames = 25;              // frames spread over the clip for the median background
  int empty_frames = 0;                    // > 0: the clip opens with this many frames without the
                                           // person; the background is their mean instead
  // Per view, in the videos' order: a video, image, or image folder or pattern of the empty
  // scene; the background is the mean of up to `background_frames` of its frames. Not with
  // empty_frames.
  std::vector<std::filesystem::path> background;
  // The foreground threshold with `background` unless one is given: a scene recorded apart
  // differs from the clip by noise and compression.
  static constexpr double k_scene_foreground_threshold = 5.5;
  double lost_view_foreground = 0.1;       // a view whose mean p_f under the model (at the last estimate)
                                           // is below this has lost the person: left out of the frame's search
  // The lost-track test's keypoint residual (FrameRecord::keypoint_residual) above which the
  // estimate has lost the person the detector sees.
  double lost_keypoint_residual = 0.25;
  double root_pivot = 0.0;                 // > 0: the root's rotations turn the body about the point this far
                                           // up the torso's axis (0..1), not the pelvis (model/pose.hpp RootPivot)
  // Diagnostics: every searched frame's search starts from that frame's true pose (its values of
  // the search DOFs, no velocity) instead of the last estimate, so a frame's error is how far the
  // likelihood's peak lies from the truth within the search's reach. Needs the truth per frame.
  bool search_from_truth = false;
  bool fit_shape = true;                   // fit the primitives' shapes to the first frame's silhouettes
  ShapeFitOptions shape_fit;               // its `lengths`: the fit-shape-radii-only option, negated
  // The fields and their checks: track/options_schema.hpp.
  void validate() const;                   // throws Error naming the option ("seed: ...")
  double foreground_threshold_used() const;
  // How each view is observed with these options and `likelihood` (the tracker's, and init's
  // before there is a tracker).
  ObserverOptions observer_options(const LikelihoodConfig& likelihood) const;
  bool fits_shape() const { return fit_shape || !shape_fit.lengths; }   // radii-only implies a fit
};

// The skeleton, the initial pose (one frame of channel values) and where they came from.
struct InitialPose {
  BvhFile skeleton;                        // the skeleton (motion: the initial frame only)
  std::vector<double> frame;               // skeleton.channel_count values
  std::string source;                      // for messages
};
// `--init-bvh FILE:FRAME` with an optional `--skeleton FILE.bvh` whose joints and channels must
// match the init file's. Errors name the file.
InitialPose initial_pose_from_bvh(const std::string& file_and_frame, const std::filesystem::path& skeleton = {});
// Throws Error, at `where`, unless `other` (`what`: "the initial pose", "--truth") has the joints and
// channels of `own`, so that its channel values drive `own`.
void check_same_skeleton(const Skeleton& own, const Skeleton& other, const std::string& where, std::string_view what);
// `--init POSE.json` ({"channels": [...]} over all channels of the skeleton, and/or
// {"dofs": {"<joint>.<channel>": value, ...}} over Roberts' 22 DOFs on top of the skeleton's
// first frame) with `--skeleton FILE.bvh` (required). Errors name the file and key. The DOFs and
// their limits are those of `body` (a mapping file; empty: the skeleton family's built-in).
InitialPose initial_pose_from_json(const std::filesystem::path& pose_json, const std::filesystem::path& skeleton,
                                   const std::filesystem::path& body = {});

// One tracked frame.
struct FrameRecord {
  int frame = 0;                           // index in the videos
  std::vector<double> channels;            // the estimate as channel values (skeleton order)
  std::vector<double> dofs;                // the estimate in the search space
  std::vector<glm::dvec3> markers;         // humaneva_markers, metres
  // Of the estimate, against the appearance model the search used (on the first frame, the one
  // initialised from it).
  CueTerms terms;
  // False for a frame predicted right after a restore(): no frame is observed yet to score it
  // against, so frames.jsonl has null for its score and terms.
  bool scored = true;
  OptimizerSummary search;                 // empty optimizer name for the first frame (the given pose)
  std::optional<CueTerms> truth;           // diagnostics: a given true pose's terms, scored as the search scored,
  std::optional<CueTerms> truth_estimate;  // and the estimate's (= terms)
  // Per view: the estimate's model labels at the working size (CV_32S, as Tracker::labels gives
  // them), from the frame's one render of the estimate: for overlays.
  std::vector<cv::Mat> labels;
  // Renderer calls of this frame outside its searches (the optimiser's batches, the first frame's
  // shape fit): one per searched or predicted frame (the estimate), one more for a given truth;
  // on the first frame the given pose's labels, the fitted body's (with fit_shape) and the estimate.
  int renders = 0;
  // Of the search's search.evaluations hypotheses, those the scorers rendered (the rest the
  // pre-filter scored by their keypoint and prior terms alone: LikelihoodConfig::prefilter_margin).
  long long rendered_hypotheses = 0;
  int views_used = 0;
  std::vector<double> view_foreground;     // per view: mean p_f under the model at the last estimate (the person seen)
  std::vector<int> lost_views;             // views left out of this frame (0-based)
  // The lost-track test (docs/tracking.md): every view lost (no search), or the keypoints
  // disagree with the estimate. A lost frame holds the last estimate and leaves the appearance
  // model as it was; the run re-initialises from it (`reinit`: the frame was tracked again from
  // a pose init found on it).
  double keypoint_residual = -1;           // median over the views with detections of the median
                                           // distance (× the person's image height) from each confident
                                           // detection to the estimate's keypoint (or its mirror); -1: none
  bool lost = false;
  bool reinit = false;
  double observe_ms = 0, render_ms = 0, search_ms = 0, appearance_ms = 0, total_ms = 0;
  nlohmann::json to_json(const SearchSpace& space) const;   // one frames.jsonl line
};

// Why a first frame shows little of the person after a median background start, and what to
// give: the one wording of the tracker's refusals and of track's and batch's warning.
inline constexpr const char* k_median_start_reason =
    "the background started from the clip's temporal median, which holds a person who stays: give empty frames "
    "(--empty-frames N) if the clip opens without the person, or the empty scene (--background)";

class KeypointDetector;   // keypoints/detector.hpp

class Tracker {
public:
  // `cameras` are the calibrated cameras, already fitted to the videos (fit_to_video).
  Tracker(InitialPose init, std::vector<Camera> cameras, const TrackerOptions& options);
  ~Tracker();
  Tracker(const Tracker&) = delete;
  Tracker& operator=(const Tracker&) = delete;

  // Every view's background from frames[v][k] (as read): their temporal median (the person moves
  // through them), or their mean and variance when they are empty of the person.
  void initialise_background(const std::vector<std::vector<cv::Mat>>& frames, BackgroundInit mode = BackgroundInit::Median);
  // The same for one view, so that a caller need hold only one view's frames at a time.
  // `person`: where the person may be in each frame, for the median (ViewObserver::initialise_background).
  void initialise_background(int view, std::span<const cv::Mat> frames, BackgroundInit mode, std::span<const cv::Mat> person = {});
  // One frame of every view (BGR at the calibrated size). The first call initialises the
  // appearance model from the initial pose and reports that pose; later calls search. `truth`
  // (channel values, optional) is scored against the same frame and appearance model as the
  // search's hypotheses, into record.truth: is the likelihood's peak at the truth? With
  // `search_from_truth` the search starts from it (Error without it on a searched frame).
  FrameRecord track(std::span<const cv::Mat> frames, int index, std::span<const double> truth = {});
  // The next track() call's 2D keypoints (keypoints/keypoints.hpp): one KeypointFrame per view,
  // in input-image pixels; a view's empty frame has none. In each view the person nearest the
  // last estimate's projected keypoints is taken, and the keypoint cue scores the search's
  // hypotheses against them (LikelihoodConfig::keypoint_weight). Used by that call only. Throws
  // Error when the body lacks a part the keypoints need, or on a view count mismatch.
  void set_keypoints(std::span<const KeypointFrame> per_view);
  // The last estimate's keypoints (before the first frame, the initial pose's) in view `view`'s
  // input image, lens distortion included, confidence 1 (0 behind the camera): where a detector
  // should look for the person next. Throws Error like set_keypoints for a body without them.
  KeypointSet projected_keypoints(int view) const;
  // Frame `index` without an observation (a corrupt frame): the pose moves on at the last
  // frame's velocity, within the limits; the observation and appearance model stay as they were.
  // Scored against the last observed frame; right after a restore() (a resumed run) there is
  // none, so the pose is only rendered (FrameRecord::scored false). Throws Error before the
  // first frame, which must be observed.
  FrameRecord predict(int index);

  // After a lost frame: the next track() call (on that frame again, or the next) searches from
  // `channels` (a pose init found there), with no velocity.
  void restart(std::span<const double> channels);

  // The terms of a pose (channel values) as the last tracked frame's search scored: against that
  // frame's views (those the search used) and observations, and the appearance model as it is
  // now (after that frame's update). Throws Error before a frame has been tracked (or after a
  // restore(), until the next one).
  CueTerms score_pose(std::span<const double> channels);
  // Model labels of a pose (channel values) in every view at the working size, rendered on their
  // own (a record's labels come from its frame's one render).
  std::vector<cv::Mat> labels(std::span<const double> channels);
  const ViewObserver& observer(int view) const { return *views_[static_cast<std::size_t>(view)].observer; }
  // Whether the backgrounds started from the clip's temporal median (no empty frames or scene given).
  bool median_start() const { return median_start_; }
  // The size c2f's coarse stages score at (TrackerOptions::coarse_work_size); {0, 0} when none.
  cv::Size coarse_work_size() const { return options_.coarse_work_size; }
  int views() const { return static_cast<int>(views_.size()); }

  const Skeleton& skeleton() const { return init_.skeleton.skeleton; }
  const BvhFile& skeleton_file() const { return init_.skeleton; }
  const BodyModel& body() const { return body_; }   // with the fitted shapes under fit_shape
  const ShapeFitSummary& shape_fit() const { return shape_fit_; }   // empty shapes unless fit_shape
  const SearchSpace& search_space() const { return space_; }
  const PoseSpace& pose_space() const { return pose_; }
  const TrackerOptions& options() const { return options_; }
  std::string device() const;
  int frames_tracked() const { return state_.frame + (started_ ? 1 : 0); }

  // The whole state between frames: TrackState, appearance model, background models, frame count.
  // Without backgrounds, "backgrounds" is left an empty array for the caller to fill with each
  // view's observer(v).background() bytes (a checkpoint writes them from the models, uncopied).
  nlohmann::json state(bool backgrounds = true) const;
  void restore(const nlohmann::json& state);   // throws Error naming the key

private:
  class CountingRenderer;
  // One view: its observer, working-size camera and this frame's observation (and the coarse
  // one), the last estimate's labels there, and whether this frame's search uses it.
  struct TrackedView {
    std::unique_ptr<ViewObserver> observer;
    Camera camera;
    ViewObservation observation;
    std::optional<CoarseObservation> coarse;   // with coarse_work_size
    cv::Mat estimate_labels;                   // CV_32S; empty before the first estimate
    bool active = false;
  };

  void observe(std::span<const cv::Mat> frames, FrameRecord& record);
  // Labels of `channels` in every view, geometry only (renders into labels_).
  const BatchResult& render_labels(std::span<const double> channels);
  // Mean p_f of this frame's observation under the last estimate's labels, per view (0 where it
  // projects into no pixel); the views whose foreground holds it (all but the lost ones) become
  // the active set, and the order of cameras_ and observations_.
  void select_views(FrameRecord& record);
  std::span<const Camera> active_cameras() const { return std::span(cameras_).first(active_count_); }
  std::span<const ViewObservation> active_observations() const { return std::span(observations_).first(active_count_); }
  // set_frame of the search's scorer: this frame's active views and the appearance model.
  void target_scorer();
  void require_scorer_frame() const;   // Error unless target_scorer() ran since the views last changed
  // The frame's one render of the estimate `channels` (the scorer's frame set): its terms, and its
  // labels in every view into the record and views_. Its result is the scorer's last_result().
  void render_estimate(std::span<const double> channels, FrameRecord& record);
  void finish(std::span<const double> params, FrameRecord& record);
  void set_shape(std::vector<PartShape> shape);   // body_ and the scorer from the mapping's body
  // The given keypoints of every view as the scorer reads them (working pixels, the person's
  // height), for the person nearest the last estimate; views without any get height 0.
  void prepare_keypoints();
  // On the first frame, whose pose is given: the body's keypoints refitted to this person's
  // detections there (fit_keypoint_model), from the defaults.
  void refit_keypoints();

  InitialPose init_;
  TrackerOptions options_;
  BodyModel mapping_body_, body_;          // the mapping's, and the one tracked with (shape fitted)
  ShapeFitSummary shape_fit_;
  PoseSpace pose_;
  SearchSpace space_;
  LikelihoodConfig likelihood_;
  std::unique_ptr<CountingRenderer> renderer_;
  std::vector<TrackedView> views_;
  // Derived from views_ by select_views: the active views' cameras and observations first (the
  // search's), then the others' (the estimate's render covers every view); order_ maps them to
  // views_. The coarse ones: the active views'.
  std::vector<Camera> cameras_;
  std::vector<ViewObservation> observations_;
  std::vector<std::size_t> order_;
  std::size_t active_count_ = 0;
  std::vector<Camera> coarse_cameras_;
  std::vector<ViewObservation> coarse_observations_;
  std::unique_ptr<Scorer> coarse_scorer_;
  AppearanceModel appearance_;
  std::unique_ptr<Scorer> scorer_;
  bool scorer_targeted_ = false;   // scorer_ holds the last observed frame's active views
  std::unique_ptr<Optimizer> optimizer_;
  TrackState state_;
  bool started_ = false;
  bool median_start_ = false;   // the backgrounds started from a temporal median: for the first frame's errors
  std::string median_hint() const;   // " (the background started from ...)" after a median start, else ""
  std::vector<double> frames_scratch_;
  BatchResult labels_;
  // The keypoint cue: where the body's keypoints are (from the body in use), the person's
  // height between the nose and the ankles at the rest pose (metres), and the next frame's
  // detections: as given, per view (views_ order), then the active views' and the coarse ones.
  KeypointModel keypoint_model_;
  bool keypoint_model_ok_ = false;
  double keypoint_height_m_ = 0;
  std::vector<KeypointFrame> given_keypoints_;
  std::vector<ViewKeypoints> view_keypoints_, active_keypoints_, coarse_keypoints_;
  std::vector<ViewKeypoints> chosen_keypoints_;   // view_keypoints_ before the gate: for the lost-track test
  // The lost-track test's keypoint residual of `channels` against chosen_keypoints_.
  double keypoint_residual(std::span<const double> channels) const;
};

// MoveNet in every view of `frames` (the next frame's), each in the crop about the tracker's
// projected estimate (crop_from_keypoints), so it follows the tracked person: the keypoints
// `--keypoints detect` hands set_keypoints, one person per view.
std::vector<KeypointSet> detect_about_estimate(KeypointDetector& detector, const Tracker& tracker, std::span<const cv::Mat> frames);

// A summary's "coarse_work_size": [W, H], or null when the tracker has none.
nlohmann::json coarse_size_json(const Tracker& tracker);

// Mean per-joint position error (mm) between two sets of the 15 markers.
double mpjpe_mm(std::span<const glm::dvec3> a, std::span<const glm::dvec3> b);

}  // namespace hypotrack
