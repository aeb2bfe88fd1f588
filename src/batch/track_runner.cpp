#include "hypotrack/batch/track_runner.hpp"

#include <fmt/format.h>
#include <algorithm>
#include <chrono>
#include <fstream>
#include <iostream>
#include <opencv2/videoio.hpp>
#include <optional>
#include <set>
#include <span>
#include <utility>

#include "hypotrack/batch/checkpoint.hpp"
#include "hypotrack/eval/eval.hpp"
#include "hypotrack/init/initialise.hpp"
#include "hypotrack/init/silhouette_init.hpp"
#include "hypotrack/io/bvh.hpp"
#include "hypotrack/io/frames.hpp"
#include "hypotrack/keypoints/detector.hpp"
#include "hypotrack/keypoints/openpose_import.hpp"
#include "hypotrack/likelihood/config.hpp"
#include "hypotrack/observe/observer.hpp"
#include "hypotrack/render/renderer.hpp"
#include "hypotrack/track/track_output.hpp"
#include "hypotrack/util/atomic_file.hpp"
#include "hypotrack/util/error.hpp"
#include "hypotrack/util/temp_folder.hpp"
#include "hypotrack/util/text_file.hpp"

namespace hypotrack::batch {
namespace fs = std::filesystem;
namespace {

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

// A warning on stderr: the command's (`track`, `init`), or naming the batch's sequence.
void warn(const TrackJob& job, const std::string& text) {
  std::cerr << (job.name.empty() ? fmt::format("{}: warning: {}", job.command, text)
                                 : fmt::format("hypotrack: warning: {}: {}", job.name, text))
            << '\n';
}

// How many frames of the range the videos hold (the shortest source's count).
int frames_in_range(const FrameRange& range, int frame_count) {
  const int stop = range.stop < 0 ? frame_count : std::min(range.stop, frame_count);
  return stop > range.start ? (stop - range.start + range.step - 1) / range.step : 0;
}

// The channel values of a frames.jsonl line: its DOFs (exact: JSON doubles round-trip) through the pose space.
std::vector<double> channels_of(const nlohmann::json& line, const Tracker& tracker) {
  const auto& names = tracker.search_space().names;
  std::vector<double> params(names.size());
  for (std::size_t d = 0; d < names.size(); ++d) params[d] = line.at("dofs").at(names[d]).get<double>();
  std::vector<double> channels(static_cast<std::size_t>(tracker.skeleton().channel_count));
  tracker.pose_space().to_frame(params, channels);
  return channels;
}

// frames.jsonl read a line at a time from the start, so that the finishing passes hold one
// frame's record and never the whole motion (memory stays flat however long the sequence).
class RecordedFrames {
 public:
  explicit RecordedFrames(fs::path path) : path_(std::move(path)), in_(open_text_file(path_, text_kind::kRecords)) {}
  // The next line; nullopt at the end.
  std::optional<nlohmann::json> try_next() {
    std::string text;
    if (!read_record_line(in_, text, path_, line_ + 1, text_kind::kRecords)) return std::nullopt;
    ++line_;
    return nlohmann::json::parse(text);
  }
  nlohmann::json next() {
    auto line = try_next();
    if (!line) fail_at(path_, line_, "ends early");
    return std::move(*line);
  }

 private:
  fs::path path_;
  std::ifstream in_;
  int line_ = 0;
};

// A view that loses the person: a warning when it does, and a note when it finds them again.
class LostViewWarnings {
public:
  LostViewWarnings(const TrackJob& job, const std::vector<Camera>& cameras) : job_(job), cameras_(cameras), lost_(cameras.size(), 0) {}
  void update(const FrameRecord& record) {
    for (std::size_t v = 0; v < cameras_.size(); ++v) {
      const bool now =
          std::find(record.lost_views.begin(), record.lost_views.end(), static_cast<int>(v)) != record.lost_views.end();
      if (now && !lost_[v])
        warn(job_, fmt::format("frame {}: camera {} ('{}') has lost the person (mean foreground {:.3f} under the model, below "
                               "{}); tracking on with {} of {} views",
                               record.frame, v + 1, cameras_[v].name, record.view_foreground[v], job_.options.lost_view_foreground,
                               record.views_used, cameras_.size()));
      else if (!now && lost_[v])
        std::cerr << fmt::format("{}frame {}: camera {} ('{}') sees the person again\n",
                                 job_.name.empty() ? "track: " : "hypotrack: " + job_.name + ": ", record.frame, v + 1,
                                 cameras_[v].name);
      lost_[v] = now ? 1 : 0;
    }
  }

private:
  const TrackJob& job_;
  const std::vector<Camera>& cameras_;
  std::vector<char> lost_;
};

// Each frame's 2D keypoints for the keypoint cue (RunOptions::keypoints): MoveNet run here on
// every view, in the crop about the tracker's projected estimate (so it follows the tracked
// person), its keypoints written to keypoints/cam<K>/ as the `keypoints` command writes them;
// or read from a folder made elsewhere; or none.
class KeypointSource {
 public:
  KeypointSource(const TrackJob& job, const fs::path& out_dir, int views) {
    if (job.keypoints == "none") return;
    if (job.keypoints == "detect") {
      DetectorOptions options;
      options.model = parse_movenet_model(job.keypoint_model);
      options.views = views;
      detector_.emplace(options);
      dir_ = out_dir / "keypoints";
      for (int v = 0; v < views; ++v) fs::create_directories(openpose_json_path(dir_, v + 1, 0).parent_path());
    } else {
      dir_ = job.keypoints;
      if (!is_folder(dir_))
        throw Error(fmt::format("keypoints: {} is not a folder (give detect, none or a folder of keypoint files)", dir_.string()));
      clip_ = read_keypoints(dir_, views, -1);
    }
  }
  bool active() const { return detector_ || clip_; }
  std::string source() const { return detector_ ? "detect" : clip_ ? dir_.string() : "none"; }
  const KeypointDetector* detector() const { return detector_ ? &*detector_ : nullptr; }

  // Who may be the person in every view of video frame `index` before there is an estimate, for
  // init to choose among (choose_people): MoveNet's finds in the search crops, or every person
  // of a given file.
  std::vector<std::vector<KeypointSet>> initial(std::span<const cv::Mat> frames, int index) {
    if (detector_) return detector_->candidates(frames);
    if (!clip_) throw Error("init: keypoints none: no keypoints to find the first pose from");
    std::vector<std::vector<KeypointSet>> out;
    for (KeypointFrame& view : frame(frames, index, nullptr)) out.push_back(std::move(view.people));
    return out;
  }

  // Where the person may be in frames of one view, for the median background (learn_background):
  // one MoveNet pass over each whole frame (detect only; none otherwise).
  PersonMasks person_masks() {
    if (!detector_) return {};
    return [this](int, std::span<const cv::Mat> frames) {
      std::vector<CropSquare> crops;
      for (const cv::Mat& f : frames) crops.push_back(whole_image_crop(f.size()));
      const std::vector<KeypointSet> found = detector_->infer(frames, crops);
      std::vector<cv::Mat> masks;
      for (std::size_t k = 0; k < frames.size(); ++k) masks.push_back(person_mask(found[k], frames[k].size()));
      return masks;
    };
  }

  // MoveNet in every view in the crop about world keypoints `points` (detect only).
  std::vector<KeypointSet> about(std::span<const cv::Mat> frames, std::span<const glm::dvec3> points,
                                 const std::vector<Camera>& cameras) {
    std::vector<std::optional<CropSquare>> crops;
    for (std::size_t v = 0; v < frames.size(); ++v)
      crops.push_back(crop_from_keypoints(project_keypoints(cameras[v], points), frames[v].size()));
    return detector_->detect(frames, crops);
  }

  // The keypoints of video frame `index` in every view, in the videos' pixels.
  std::vector<KeypointFrame> frame(std::span<const cv::Mat> frames, int index, const Tracker* tracker) {
    std::vector<KeypointFrame> out(frames.size());
    if (detector_) {
      const std::vector<KeypointSet> found = detect_about_estimate(*detector_, *tracker, frames);
      for (std::size_t v = 0; v < frames.size(); ++v) {
        write_openpose_json(openpose_json_path(dir_, static_cast<int>(v) + 1, index), std::span(&found[v], 1));
        out[v].people = {found[v]};
      }
      return out;
    }
    for (std::size_t v = 0; v < frames.size(); ++v) {
      const KeypointFrame* given = clip_->find(static_cast<int>(v), index);
      if (given == nullptr)
        throw Error(fmt::format("{}: no keypoints of frame {} (the folder holds frames {} to {})", dir_.string(), index,
                                clip_->first_frame, clip_->first_frame + clip_->views[v].size() - 1));
      out[v] = *given;
    }
    return out;
  }

 private:
  fs::path dir_;
  std::optional<KeypointDetector> detector_;
  std::optional<KeypointClip> clip_;
};

// What the finishing pass gathers from frames.jsonl.
struct Recorded {
  int frames = 0;
  long long hypotheses = 0, rendered = 0;
  nlohmann::json lost_views = nlohmann::json::array();   // summary.json's: per view that sat frames out, those frames
  std::vector<int> lost, reinit;                         // frames the lost-track test failed, frames re-initialised
};

Recorded read_recorded(const fs::path& jsonl, const std::vector<Camera>& cameras, const nlohmann::json& corrupt_frames) {
  std::set<int> predicted;   // a predicted frame sees nothing, so it loses no view
  for (const auto& c : corrupt_frames) predicted.insert(c.at("frame").get<int>());
  Recorded r;
  std::vector<std::vector<int>> lost(cameras.size());
  RecordedFrames lines(jsonl);
  for (auto line = lines.try_next(); line; line = lines.try_next(), ++r.frames) {
    r.hypotheses += line->at("hypotheses").get<long long>();
    r.rendered += line->value("rendered_hypotheses", 0LL);
    const int frame = line->at("frame").get<int>();
    if (line->value("lost", false)) r.lost.push_back(frame);
    if (line->value("reinit", false)) r.reinit.push_back(frame);
    if (predicted.count(frame)) continue;
    for (const auto& view : line->at("lost_views")) lost.at(std::stoul(view.get<std::string>().substr(3)) - 1).push_back(frame);
  }
  for (std::size_t v = 0; v < cameras.size(); ++v)
    if (!lost[v].empty()) r.lost_views.push_back({{"view", fmt::format("cam{}", v + 1)}, {"name", cameras[v].name}, {"frames", lost[v]}});
  return r;
}

// overlay_cam<K>.mp4 (and with png its frames), drawn as each frame is tracked from the frame's
// one render of the estimate on the view's working image (a predicted frame: the frame before,
// with the predicted pose). The frames go to intra-coded (FFV1) segments, one per stretch
// between checkpoints, closed before each checkpoint so that a resumed run keeps the segments
// its checkpoint counted (the batch removes a later, unfinished one); after the last frame they
// are joined into the MP4. Since a segment's frames decode the same however the run was split,
// a resumed run's overlays are byte-identical to an uninterrupted one's.
class OverlayWriter {
 public:
  OverlayWriter(const TrackJob& job, const fs::path& out_dir, int views, cv::Size size, double fps, int segments)
      : job_(job), out_dir_(out_dir), views_(views), size_(size), fps_(fps), segments_(segments) {
    if (job.overlay_png)
      for (int v = 0; v < views; ++v) fs::create_directories(out_dir / fmt::format("overlay_cam{}", v + 1));
  }
  int segments() const { return segments_ + (writers_.empty() ? 0 : 1); }

  void write(const FrameRecord& record, const Tracker& tracker) {
    if (writers_.empty()) open();
    for (int v = 0; v < views_; ++v) {
      const cv::Mat image = overlay_image(tracker.observer(v).working_image(), record.labels.at(static_cast<std::size_t>(v)));
      writers_[static_cast<std::size_t>(v)].write(image);
      if (job_.overlay_png)
        write_image_atomic(out_dir_ / fmt::format("overlay_cam{}", v + 1) / fmt::format("{:06}.png", record.frame), image);
    }
  }
  // Before a checkpoint: the segment so far becomes whole.
  void close() {
    if (writers_.empty()) return;
    for (auto& w : writers_) w.release();
    writers_.clear();
    ++segments_;
  }
  // After the last frame: the segments joined into overlay_cam<K>.mp4, then removed.
  void finish(int frames) {
    close();
    for (int v = 0; v < views_; ++v) {
      const auto path = out_dir_ / fmt::format("overlay_cam{}.mp4", v + 1);
      // FFmpeg alone: OpenCV's fallbacks would read a '%' in the path as an image pattern.
      cv::VideoWriter out(path.string(), cv::CAP_FFMPEG, cv::VideoWriter::fourcc('m', 'p', '4', 'v'), fps_, size_);
      if (!out.isOpened()) throw Error(fmt::format("{}: cannot open the overlay video for writing", path.string()));
      int joined = 0;
      cv::Mat image;
      for (int s = 0; s < segments_; ++s) {
        const auto segment = segment_path(v, s);
        cv::VideoCapture in(segment.string(), cv::CAP_FFMPEG);
        if (!in.isOpened()) fail_at(segment, 0, "cannot read the overlay segment back");
        while (in.read(image)) {
          out.write(image);
          ++joined;
        }
      }
      out.release();
      for (int s = 0; s < segments_; ++s) fs::remove(segment_path(v, s));
      // VideoWriter reports no write errors (a full disk): read each overlay back.
      bool whole = false;
      try {
        whole = joined == frames && probe_video(path).frame_count == frames;
      } catch (const Error&) {
      }
      if (!whole) fail_at(path, 0, "write failed (the overlay video does not read back)");
    }
  }

 private:
  fs::path segment_path(int view, int segment) const {
    return out_dir_ / fmt::format(".overlay_cam{}.{}.mkv", view + 1, segment);
  }
  void open() {
    for (int v = 0; v < views_; ++v) {
      const auto path = segment_path(v, segments_);
      writers_.emplace_back(path.string(), cv::CAP_FFMPEG, cv::VideoWriter::fourcc('F', 'F', 'V', '1'), fps_, size_);
      if (!writers_.back().isOpened()) throw Error(fmt::format("{}: cannot open an overlay segment for writing", path.string()));
    }
  }

  const TrackJob& job_;
  fs::path out_dir_;
  int views_;
  cv::Size size_;
  double fps_;
  int segments_;   // closed segments
  std::vector<cv::VideoWriter> writers_;
};

// Per-frame MPJPE against the ground truth (markers, or a BVH whose frame k is video frame k),
// over the tracked frames.
std::optional<EvalResult> evaluate_against_truth(const TrackJob& job, const fs::path& out_dir) {
  if (!job.truth) return std::nullopt;
  const auto& truth_path = *job.truth;
  MarkerSequence truth =
      truth_path.extension() == ".bvh" ? bvh_marker_sequence(read_bvh(truth_path), truth_path.string()) : read_marker_sequence(truth_path);
  const MarkerSequence estimate = read_marker_sequence(out_dir / "frames.jsonl");
  MarkerSequence matched{truth.source, {}, {}};
  for (const int frame : estimate.frames) {
    const auto it = std::lower_bound(truth.frames.begin(), truth.frames.end(), frame);
    if (it == truth.frames.end() || *it != frame)
      throw Error(fmt::format("{}: no ground truth for tracked frame {}", truth_path.string(), frame));
    matched.frames.push_back(frame);
    matched.markers.push_back(std::move(truth.markers[static_cast<std::size_t>(it - truth.frames.begin())]));   // each frame once
  }
  return evaluate(matched, estimate);
}

// `track`'s sink: never a checkpoint; the progress bar after every frame.
class ProgressSink final : public CheckpointSink {
public:
  explicit ProgressSink(bool on) : on_(on) {}
  ~ProgressSink() override {
    if (bar_) bar_->end();
  }
  bool due() const override { return false; }
  void save(int, const std::function<CheckpointState()>&) override {}
  void frame_done(int frame, int total, int index, long long hypotheses) override {
    if (!bar_) bar_.emplace(on_, total);
    hypotheses_ += hypotheses;
    bar_->update(frame + 1, index, std::chrono::duration<double>(Clock::now() - start_).count(), hypotheses_);
  }

private:
  bool on_;
  std::optional<ProgressBar> bar_;
  long long hypotheses_ = 0;
  const Clock::time_point start_ = Clock::now();
};

InitialPose initial_pose(const SequenceSpec& spec, const fs::path& body) {
  const fs::path skeleton = spec.skeleton.value_or(fs::path());
  if (spec.init_frame >= 0) return initial_pose_from_bvh(fmt::format("{}:{}", spec.init_file.string(), spec.init_frame), skeleton);
  return initial_pose_from_json(spec.init_file, skeleton, body);
}

// skeleton.bvh as find_first_pose wrote it; with a given skeleton, that file's automatic body
// mapping (derived from its whole motion, which skeleton.bvh's one frame does not hold).
InitialPose first_pose_file(const fs::path& out_dir, const fs::path& given) {
  InitialPose init;
  init.skeleton = read_bvh(out_dir / "skeleton.bvh");
  if (!given.empty()) init.skeleton.skeleton.auto_mapping = read_bvh(given).skeleton.auto_mapping;
  init.frame.assign(init.skeleton.motion.values.begin(), init.skeleton.motion.values.end());
  return init;
}

// Init without keypoints (keypoints none): each view's foreground on the frame against the
// background the tracker learns (the same options and frames: the empty frames, the empty scene,
// or the clip's temporal median), and a renderer for the search. The tracker learns its own
// afterwards: it is built from the skeleton init finds.
class SilhouetteSource {
 public:
  SilhouetteSource(const TrackJob& job, const std::vector<Camera>& cameras, int frame_count) {
    const auto t0 = Clock::now();
    likelihood_ = job.options.config.empty() ? LikelihoodConfig{} : load_likelihood_config(job.options.config);
    const ObserverOptions oo = job.options.observer_options(likelihood_);
    for (const Camera& camera : cameras) observers_.push_back(std::make_unique<ViewObserver>(camera, oo));
    learn_background([&](int view, std::span<const cv::Mat> frames, BackgroundInit mode, std::span<const cv::Mat> person) {
      observers_[static_cast<std::size_t>(view)]->initialise_background(frames, mode, person);
    }, job.videos, job.options, frame_count);
    RendererOptions ro;
    ro.backend = job.options.backend;
    ro.validation = job.options.validation;
    ro.faults = job.options.faults;
    renderer_ = make_renderer(ro);
    background_ms_ = ms_since(t0);
  }
  double background_ms() const { return background_ms_; }

  InitResult find(std::span<const cv::Mat> frames, int index, const InitOptions& options, const BvhFile* skeleton,
                  const fs::path& body) {
    std::vector<Camera> cameras;
    std::vector<ViewObservation> views;
    for (std::size_t v = 0; v < observers_.size(); ++v) {
      observers_[v]->observe(frames[v]);
      cameras.push_back(observers_[v]->camera());
      views.push_back(observers_[v]->view());
    }
    try {
      return initialise_from_silhouettes(*renderer_, cameras, views, likelihood_, options, skeleton, body);
    } catch (const PersonNotSeen& e) {
      throw PersonNotSeen(fmt::format("{} on frame {}", e.what(), index));
    }
  }

 private:
  LikelihoodConfig likelihood_;
  std::vector<std::unique_ptr<ViewObserver>> observers_;
  std::unique_ptr<Renderer> renderer_;
  double background_ms_ = 0.0;
};

// The job's init settings, for either method.
InitOptions init_options(const TrackJob& job) {
  InitOptions options;
  options.height_m = job.height;
  options.pose_motions = job.init_poses;
  options.seed = job.options.seed;
  return options;
}

// Init on one frame of every view from its keypoints: the person the views agree on among each
// view's candidates (choose_people), fitted, detected again in every view in the crop about the
// fitted pose (as the tracker's frames are) and fitted again.
// `skeleton`: keep its lengths (null: the template, scaled). Adds the detection time to
// `detect_ms`. Throws Error when the keypoints do not place the person.
// `used`: the keypoints of the final fit.
InitResult init_on_frame(const TrackJob& job, const std::vector<Camera>& cameras, KeypointSource& keypoints,
                         std::span<const cv::Mat> frames, int index, const BvhFile* skeleton, double& detect_ms,
                         std::vector<KeypointSet>* used = nullptr) {
  const InitOptions options = init_options(job);
  const auto t0 = Clock::now();
  const std::vector<std::vector<KeypointSet>> candidates = keypoints.initial(frames, index);
  detect_ms += ms_since(t0);
  std::vector<KeypointSet> found = choose_people(cameras, candidates, options);
  const fs::path body = skeleton != nullptr ? job.options.body : fs::path();
  InitResult result = initialise_from_keypoints(cameras, found, options, skeleton, body);
  if (keypoints.detector() != nullptr) {
    const auto t1 = Clock::now();
    const std::vector<KeypointSet> again = keypoints.about(frames, result.keypoints, cameras);
    detect_ms += ms_since(t1);
    std::vector<std::vector<KeypointSet>> looks;   // per view the second look first, then the first
    for (std::size_t v = 0; v < again.size(); ++v) looks.push_back({again[v], found[v]});
    found = choose_people(cameras, looks, options);
    result = initialise_from_keypoints(cameras, found, options, skeleton, body);
  }
  if (used != nullptr) *used = std::move(found);
  return result;
}

// The template is also measured on later frames of the video (init/initialise.hpp): up to
// kSizingFrames - 1 more, every kSizingStep-th frame read after the first pose's (a fifth of a
// second apart at 30 frames/s), so that one frame where few keypoints triangulate does not fix
// the skeleton for the whole track.
constexpr int kSizingFrames = 5;
constexpr int kSizingStep = 6;

// The person's keypoints in the sizing frames that `reader` reads next (frames with an empty or
// undecodable view are skipped). Detected as the tracker's frames are, in the crop about where
// the person was: the found pose's keypoints, then each sizing frame's triangulated ones.
std::vector<std::vector<KeypointSet>> sizing_keypoints(MultiViewReader& reader, KeypointSource& keypoints,
                                                       const std::vector<Camera>& cameras, const InitOptions& options,
                                                       const InitResult& found, std::vector<int>& indices, double& detect_ms) {
  std::vector<std::vector<KeypointSet>> out;
  std::array<glm::dvec3, kCocoKeypointCount> last = found.keypoints;
  std::vector<cv::Mat> frames;
  int index = 0;
  for (int read = 1; static_cast<int>(out.size()) + 1 < kSizingFrames && reader.read(frames, index); ++read) {
    TempFolder::throw_if_interrupted();
    if (read % kSizingStep != 0 || std::any_of(frames.begin(), frames.end(), [](const cv::Mat& f) { return f.empty(); }))
      continue;
    const auto t0 = Clock::now();
    try {
      out.push_back(keypoints.detector() != nullptr ? keypoints.about(frames, last, cameras)
                                                    : choose_people(cameras, keypoints.initial(frames, index), options));
    } catch (const Error&) {   // an imported folder that ends before the video: no more sizing frames
      break;
    }
    detect_ms += ms_since(t0);
    indices.push_back(index);
    const TriangulatedKeypoints points = triangulate_keypoints(cameras, out.back(), options);
    for (int k = 0; k < kCocoKeypointCount; ++k)
      if (points[static_cast<std::size_t>(k)].valid) last[static_cast<std::size_t>(k)] = points[static_cast<std::size_t>(k)].position;
  }
  return out;
}

// The first pose found by init (job.init has no skeleton) on the range's first frame that shows
// the person (the frames before it are not tracked): from the keypoints, or with keypoints none
// from the foregrounds (init/silhouette_init.hpp); skeleton.bvh (the skeleton at that pose) and
// init.json (how it was found) written to out_dir.
InitialPose find_first_pose(const TrackJob& job, const std::vector<Camera>& cameras, KeypointSource& keypoints, int frame_count,
                            const fs::path& out_dir, bool timings, nlohmann::json& report) {
  if (job.init_skeleton.empty() && !job.options.body.empty())
    throw Error("body: a body mapping is for a given skeleton: give the skeleton too (--skeleton), or no mapping for the "
                "template skeleton init scales");
  std::optional<BvhFile> given;
  if (!job.init_skeleton.empty()) given = read_bvh(job.init_skeleton);
  std::optional<SilhouetteSource> silhouettes;
  if (!keypoints.active()) silhouettes.emplace(job, cameras, frame_count);
  // Open-ended, so that the sizing frames may lie past the range (init's is its one frame).
  MultiViewReader reader(job.videos, FrameRange{job.frames.start, -1, job.frames.step}, true);
  std::vector<cv::Mat> frames;
  int index = 0, tried = 0;
  double detect_ms = 0.0;
  std::string why;
  while (reader.read(frames, index) && job.frames.contains(index)) {
    TempFolder::throw_if_interrupted();
    if (std::any_of(frames.begin(), frames.end(), [](const cv::Mat& f) { return f.empty(); })) continue;
    ++tried;
    try {
      std::vector<KeypointSet> used;
      InitResult result = silhouettes ? silhouettes->find(frames, index, init_options(job), given ? &*given : nullptr, job.options.body)
                                      : init_on_frame(job, cameras, keypoints, frames, index, given ? &*given : nullptr, detect_ms, &used);
      std::vector<int> sizing_indices;
      if (!silhouettes && !given && cameras.size() > 1) {
        const auto sizing = sizing_keypoints(reader, keypoints, cameras, init_options(job), result, sizing_indices, detect_ms);
        if (!sizing.empty()) result = initialise_from_keypoints(cameras, used, init_options(job), nullptr, {}, sizing);
      }
      write_bvh(out_dir / "skeleton.bvh", result.pose.skeleton);
      // Tracked from the file as written (six decimals), as a resumed run reads it back.
      result.pose = first_pose_file(out_dir, job.init_skeleton);
      result.pose.source = fmt::format("init (frame {})", index);
      report = std::move(result.report);
      report["frame"] = index;
      report["frames_tried"] = tried;
      if (!sizing_indices.empty()) report["sizing_frame_indices"] = sizing_indices;
      report["keypoints"] = keypoints.source();
      if (timings) {
        report["detect_ms"] = detect_ms;
        if (silhouettes) report["stage_ms"]["background"] = silhouettes->background_ms();
      } else {
        report.erase("ms");
        report.erase("stage_ms");
      }
      write_file_atomic(out_dir / "init.json", [&](std::ostream& s) { s << report.dump(2) << '\n'; });
      return std::move(result.pose);
    } catch (const PersonNotSeen& e) {   // another frame may show the person
      why = e.what();
    }
  }
  throw Error(fmt::format("{} (and in every later frame of {})", why.empty() ? "init: no frame to start on" : why,
                          job.frames.to_string()));
}

// Ground truth unless the manifest names it: synth's markers.jsonl beside the first video.
fs::path default_truth(const SequenceSpec& spec) { return spec.videos.front().parent_path() / "markers.jsonl"; }

}  // namespace

void RunOptions::validate() const {
  options.validate();
  visit_run_options(*this, [](const OptionField& f, const auto& v) { check_option(f, v); });
}

RunOptions run_options(const nlohmann::json& given) {
  RunOptions o;
  read_options(given, [&](auto&& visit) { visit_run_options(o, visit); });
  o.validate();
  return o;
}

TrackResult track_sequence(const TrackJob& job, const fs::path& out_dir, const std::optional<Checkpoint>& resume,
                           CheckpointSink& sink, bool timings) {
  const auto start = Clock::now();
  job.validate();
  const std::vector<Camera> cameras = cameras_for_videos(job.calib, job.videos, job.cameras);
  const VideoInfo info = probe_video(job.videos.front());
  const int total = frames_in_range(job.frames, info.frame_count);
  if (total == 0)
    throw Error(fmt::format("frames {}: no frame of the videos ({} frames) in range", job.frames.to_string(), info.frame_count));
  if (job.options.search_from_truth && job.truth_motion.empty())
    throw Error("search-from-truth: starts each frame's search from the true pose: give the true motion (track --truth BVH, or a manifest's truth .bvh)");
  KeypointSource keypoints(job, out_dir, static_cast<int>(cameras.size()));
  // No first pose given: init finds it (and the skeleton), and the first frame searches from it.
  const bool found_init = job.init.skeleton.skeleton.joints.empty();
  InitialPose init = job.init;
  nlohmann::json init_report = nullptr;
  int first_frame = job.frames.start;
  if (found_init) {
    if (resume) {
      init = first_pose_file(out_dir, job.init_skeleton);
      init_report = nlohmann::json::parse(read_text_file(out_dir / "init.json", text_kind::kRecords));
      init.source = fmt::format("init (frame {})", init_report.at("frame").get<int>());
    } else {
      init = find_first_pose(job, cameras, keypoints, info.frame_count, out_dir, timings, init_report);
    }
    first_frame = init_report.at("frame").get<int>();   // the frames before it do not show the person
  }
  Tracker tracker(init, cameras, job.options);
  BvhFile truth;
  if (!job.truth_motion.empty()) {
    truth = read_bvh(job.truth_motion);
    check_same_skeleton(tracker.skeleton(), truth.skeleton, job.truth_motion.string(), "--truth");
  }

  FrameRange rest = job.frames;
  rest.start = first_frame;
  const double fps = (info.fps > 0 ? info.fps : 30.0) / job.frames.step;
  int done = 0, overlay_segments = 0;
  auto corrupt_frames = nlohmann::json::array();
  nlohmann::json shape_fit = nullptr;
  double background_ms = 0;
  if (resume) {
    tracker.restore(resume->state.at("tracker"));
    done = resume->state.at("frames").get<int>();
    corrupt_frames = resume->state.value("corrupt_frames", nlohmann::json::array());
    shape_fit = resume->state.value("shape_fit", nlohmann::json(nullptr));
    overlay_segments = resume->state.value("overlay_segments", 0);
    rest.start = resume->next_frame;
  } else {
    const auto t0 = Clock::now();
    learn_background(tracker, job.videos, job.options, info.frame_count, keypoints.person_masks());
    background_ms = ms_since(t0);
    TempFolder::throw_if_interrupted();
  }
  const auto jsonl_path = out_dir / "frames.jsonl";
  std::ofstream jsonl(jsonl_path, std::ios::binary | std::ios::app);
  if (!jsonl) fail_at(jsonl_path, 0, "cannot open for writing");
  const auto flush = [&] {
    jsonl.flush();
    if (!jsonl) fail_at(jsonl_path, 0, "write failed");
  };
  std::optional<OverlayWriter> overlays;
  if (job.overlays) overlays.emplace(job, out_dir, tracker.views(), tracker.observer(0).work_size(), fps, overlay_segments);
  // What a checkpoint's background blobs view: each view's model where the tracker keeps it.
  std::vector<BackgroundModel::ByteParts> models(static_cast<std::size_t>(tracker.views()));
  const auto state = [&] {
    CheckpointState s{{{"frames", done},
                       {"tracker", tracker.state(false)},
                       {"corrupt_frames", corrupt_frames},
                       {"shape_fit", shape_fit},
                       {"overlay_segments", overlays ? overlays->segments() : 0}},
                      {}};
    auto& backgrounds = s.json["tracker"]["backgrounds"];
    for (std::size_t v = 0; v < models.size(); ++v) {
      models[v] = tracker.observer(static_cast<int>(v)).background().byte_parts();
      const auto parts = models[v].spans();
      s.blobs.emplace_back(parts.begin(), parts.end());
      backgrounds.push_back({{"$ref", v}});
    }
    return s;
  };
  LostViewWarnings lost(job, cameras);
  double observe_ms = 0, render_ms = 0, search_ms = 0, appearance_ms = 0, output_ms = 0, frame_ms_max = 0, rss_after_first = 0;
  double keypoints_ms = 0;
  bool was_lost = false;
  const auto loop_start = Clock::now();
  // A resume past the last frame (the last checkpoint came after it) tracks nothing more.
  if (rest.stop < 0 || rest.start < rest.stop) {
    MultiViewReader reader(job.videos, rest, job.on_bad_frame == "predict");
    std::vector<cv::Mat> frames;
    int index = 0;
    while (reader.read(frames, index)) {
      TempFolder::throw_if_interrupted();   // SIGINT/SIGTERM under track: unwind, removing the temporary output
      if (!job.truth_motion.empty() && index >= truth.motion.frame_count)
        throw Error(fmt::format("{}: --truth has no frame {} ({} frames)", job.truth_motion.string(), index,
                                truth.motion.frame_count));
      const auto corrupt = std::find_if(frames.begin(), frames.end(), [](const cv::Mat& f) { return f.empty(); });
      if (corrupt != frames.end()) {
        const auto& video = job.videos[static_cast<std::size_t>(corrupt - frames.begin())];
        warn(job, fmt::format("{}: frame {}: cannot decode (a corrupt frame); predicted from the frames before (on-bad-frame predict)",
                              video.string(), index));
        corrupt_frames.push_back({{"frame", index}, {"video", video.string()}});
      }
      const std::span<const double> true_pose = job.truth_motion.empty() ? std::span<const double>{} : truth.motion.frame(index);
      // Re-initialisation: init on this frame, keeping the tracked skeleton, and the tracker
      // restarted from what it found; false (the frame tracked on from the last estimate) where
      // init does not find the person.
      const bool observed = corrupt == frames.end();
      std::string not_found;
      const auto reinitialise = [&] {
        const auto k0 = Clock::now();
        try {
          double detect_ms = 0.0;
          tracker.restart(init_on_frame(job, cameras, keypoints, frames, index, &tracker.skeleton_file(), detect_ms).pose.frame);
          keypoints_ms += ms_since(k0);
          return true;
        } catch (const PersonNotSeen& e) {
          not_found = e.what();
          keypoints_ms += ms_since(k0);
          return false;
        }
      };
      const auto track_frame = [&] {
        if (keypoints.active() && observed) {
          const auto k0 = Clock::now();
          tracker.set_keypoints(keypoints.frame(frames, index, &tracker));
          keypoints_ms += ms_since(k0);
        }
        return observed ? tracker.track(frames, index, true_pose) : tracker.predict(index);
      };
      // After a lost frame the last estimate is stale: init looks for the person first. A frame
      // the lost-track test fails re-initialises and is tracked again; where init finds nobody it
      // stays lost (the last estimate holds) and the next frame tries again.
      bool reinit = was_lost && keypoints.active() && observed && reinitialise();
      FrameRecord record = track_frame();
      if (record.lost && !reinit && keypoints.active() && observed && reinitialise()) {
        reinit = true;
        record = track_frame();
      }
      record.reinit = reinit;
      if (reinit)
        warn(job, fmt::format("frame {}: the track was lost; re-initialised from the keypoints{}", index, record.lost ? ", but lost again" : ""));
      else if (record.lost && !was_lost)
        warn(job, fmt::format("frame {}: the track is lost{}; holding the last pose until the person is found", index,
                              not_found.empty() ? "" : " (" + not_found + ")"));
      was_lost = record.lost;
      if (corrupt == frames.end()) lost.update(record);   // a predicted frame sees nothing
      if (done == 0) {
        if (tracker.median_start())
          if (const std::string w = median_start_warning(record, tracker); !w.empty()) warn(job, w);
        if (tracker.options().fits_shape()) {
          shape_fit = tracker.shape_fit().to_json(tracker.body());
          if (!timings) shape_fit.erase("ms");
        }
      }
      const auto out_start = Clock::now();
      nlohmann::json line = record.to_json(tracker.search_space());
      if (!timings) line.erase("ms");   // timings differ run to run: they would break byte-identical resumes
      jsonl << line.dump() << '\n';
      if (overlays) overlays->write(record, tracker);
      output_ms += ms_since(out_start);
      if (++done == 1) rss_after_first = current_rss_mib();
      observe_ms += record.observe_ms;
      render_ms += record.render_ms;
      search_ms += record.search_ms;
      appearance_ms += record.appearance_ms;
      frame_ms_max = std::max(frame_ms_max, record.total_ms);
      sink.frame_done(done - 1, total, index, record.search.evaluations);
      fault_point("frame");
      if (sink.due()) {
        flush();
        if (overlays) overlays->close();
        sink.save(index + job.frames.step, state);
      }
    }
  }
  flush();
  jsonl.close();
  const double loop_s = std::chrono::duration<double>(Clock::now() - loop_start).count();

  // Everything else from frames.jsonl, read a line at a time (a pass to count, one for the BVH):
  // what stays in memory does not grow with the sequence.
  const auto out_start = Clock::now();
  const Recorded recorded = read_recorded(jsonl_path, cameras, corrupt_frames);
  if (recorded.frames == 0)
    throw Error(fmt::format("{}: no frames tracked in {}", job.videos.front().string(), job.frames.to_string()));
  {
    BvhFile motion = tracker.skeleton_file();
    motion.motion.frame_time = 1.0 / fps;
    motion.motion.values.clear();
    RecordedFrames lines(jsonl_path);
    write_bvh(out_dir / "motion.bvh", motion, recorded.frames, [&](int, std::span<double> values) {
      const auto channels = channels_of(lines.next(), tracker);
      std::copy(channels.begin(), channels.end(), values.begin());
    });
  }
  write_markers_trc(jsonl_path, out_dir / "markers.trc", fps, fps * job.frames.step);
  if (overlays) overlays->finish(recorded.frames);
  output_ms += ms_since(out_start);

  // Every option as the run used it (the threshold and the shape fit resolved), then what
  // the run resolved or measured.
  RunOptions used = job;
  used.options.foreground_threshold = tracker.options().foreground_threshold_used();
  used.options.fit_shape = tracker.options().fits_shape();
  nlohmann::json summary = options_json([&](auto&& visit) { visit_run_options(std::as_const(used), visit); });
  summary.update({{"frames", recorded.frames},
                  {"corrupt_frames", corrupt_frames},
                  {"views", tracker.views()},
                  {"cameras", camera_names(cameras)},
                  {"frame_range", job.frames.to_string()},
                  {"init", init.source},
                  {"first_pose", found_init ? nlohmann::json{{"found_by", "init"},
                                                             {"method", init_report.value("method", "keypoints")},
                                                             {"skeleton", init_report.value("skeleton", "")},
                                                             {"height_m", init_report.value("height_m", 0.0)},
                                                             {"report", "init.json"}}
                                            : nlohmann::json{{"found_by", "given"}}},
                  {"work_size", {tracker.observer(0).work_size().width, tracker.observer(0).work_size().height}},
                  {"coarse_work_size", coarse_size_json(tracker)},
                  {"hypotheses", recorded.hypotheses},
                  {"rendered_hypotheses", recorded.rendered},
                  {"hypotheses_per_frame", recorded.frames > 0 ? static_cast<double>(recorded.hypotheses) / recorded.frames : 0.0},
                  {"rendered_per_frame", recorded.frames > 0 ? static_cast<double>(recorded.rendered) / recorded.frames : 0.0},
                  {"shape_fit", shape_fit},
                  {"lost_views", recorded.lost_views},
                  {"lost_frames", recorded.lost},
                  {"reinit_frames", recorded.reinit},
                  {"reinits", recorded.reinit.size()},
                  {"outputs", nlohmann::json::array({"motion.bvh", "frames.jsonl", "markers.trc", "summary.json"})}});
  if (job.overlays)
    for (int v = 0; v < tracker.views(); ++v) summary["outputs"].push_back(fmt::format("overlay_cam{}.mp4", v + 1));
  if (keypoints.detector() != nullptr) summary["outputs"].push_back("keypoints/");
  if (found_init) {
    summary["outputs"].push_back("skeleton.bvh");
    summary["outputs"].push_back("init.json");
  }
  if (timings)
    summary.update({{"device", tracker.device()},
                    {"frames_per_second", loop_s > 0 ? done / loop_s : 0.0},
                    {"hypotheses_per_second", loop_s > 0 ? recorded.hypotheses / loop_s : 0.0},
                    {"ms",
                     {{"background_init", background_ms},
                      {"observation", observe_ms},
                      {"rendering", render_ms},
                      {"host_search", search_ms},
                      {"appearance", appearance_ms},
                      {"keypoints", keypoints_ms},
                      {"output", output_ms},
                      {"per_frame_mean", done > 0 ? loop_s * 1000.0 / done : 0.0},
                      {"per_frame_max", frame_ms_max},
                      {"total", ms_since(start)}}},
                    {"peak_rss_mib", peak_rss_mib()},
                    {"rss_after_first_frame_mib", rss_after_first},
                    {"rss_at_end_mib", current_rss_mib()}});
  SequenceOutcome outcome{recorded.frames, {}, nullptr};
  if (const auto eval = evaluate_against_truth(job, out_dir)) {
    outcome.error = {{"truth", job.truth->string()},
                     {"mpjpe_mm", eval->mpjpe_mm},
                     {"pa_mpjpe_mm", eval->pa_mpjpe_mm},
                     {"pck_50mm", eval->pck_50mm}};
    summary["error"] = outcome.error;
    outcome.error_mm = eval->per_frame_mm;
    for (std::size_t k = 0; job.max_error_mm > 0 && k < eval->per_frame_mm.size(); ++k)
      if (eval->per_frame_mm[k] > job.max_error_mm)
        throw Error(fmt::format("lost track: frame {} is {:.0f} mm from the ground truth (max-error-mm {})", eval->frames[k],
                                eval->per_frame_mm[k], job.max_error_mm));
  }
  write_file_atomic(out_dir / "summary.json", [&](std::ostream& s) { s << summary.dump(2) << '\n'; });
  return {outcome, summary};
}

nlohmann::json run_track(const TrackJob& job) {
  OutputFolder folder(job.out, "track", job.force);
  ProgressSink sink(job.progress);
  TrackResult result = track_sequence(job, folder.path(), std::nullopt, sink, true);
  folder.commit();
  return std::move(result.summary);
}

nlohmann::json run_init(TrackJob job) {
  const auto t0 = Clock::now();
  OutputFolder folder(job.out, "init", job.force);
  const fs::path work = folder.path() / ".track";
  create_output_folder(work);
  const int frame = job.frames.start;
  job.frames = FrameRange{frame, frame + 1, 1};
  job.overlays = job.overlay_png = true;
  job.init = InitialPose{};
  job.command = "init";
  ProgressSink quiet(false);
  const TrackResult tracked = track_sequence(job, work, std::nullopt, quiet, true);

  const fs::path& out = folder.path();
  nlohmann::json report = nlohmann::json::parse(read_text_file(work / "init.json", text_kind::kRecords));
  const BvhFile found = read_bvh(work / "motion.bvh");
  write_bvh(out / "skeleton.bvh", found);
  const auto channels = found.motion.frame(0);
  write_file_atomic(out / "pose.json", [&](std::ostream& s) {
    s << nlohmann::json{{"channels", std::vector<double>(channels.begin(), channels.end())}}.dump(2) << '\n';
  });
  // The mapping the track used, with the shapes it fitted at the first frame.
  const fs::path& mapping = job.init_skeleton.empty() ? fs::path() : job.options.body;
  BvhFile skeleton = found;
  if (!job.init_skeleton.empty()) skeleton.skeleton.auto_mapping = read_bvh(job.init_skeleton).skeleton.auto_mapping;
  const std::string mapping_text =
      mapping.empty() ? body_mapping_text(skeleton.skeleton) : read_text_file(mapping, text_kind::kBodyMapping);
  const BodyModel body = build_body_model(skeleton.skeleton, mapping);
  std::vector<PartShape> shape(body.parts.size());
  if (const auto& fit = tracked.summary.at("shape_fit"); fit.is_object())
    for (std::size_t p = 0; p < body.parts.size(); ++p) {
      const auto& j = fit.at("shape").at(body.parts[p].name);
      shape[p] = {{j.at("radius")[0].get<double>(), j.at("radius")[1].get<double>()},
                  j.at("length").get<double>(),
                  {j.at("shift")[0].get<double>(), j.at("shift")[1].get<double>(), j.at("shift")[2].get<double>()}};
    }
  write_file_atomic(out / "body.yaml", [&](std::ostream& s) {
    s << "# hypotrack body mapping (docs/body_model.md): the shape init fitted to the person in " << job.videos.front().string()
      << " frame " << frame << "\n"
      << shaped_body_mapping(mapping_text, body, shape);
  });
  for (std::size_t v = 0; v < job.videos.size(); ++v)
    fs::rename(work / fmt::format("overlay_cam{}", v + 1) / fmt::format("{:06}.png", frame), out / fmt::format("overlay_cam{}.png", v + 1));
  // The found pose under the likelihood, at the shape fitted there.
  const nlohmann::json line = RecordedFrames(work / "frames.jsonl").next();
  report["likelihood"] = {{"score", line.at("score")}, {"terms", line.at("terms")}, {"view_foreground", line.at("view_foreground")}};
  report["markers"] = line.at("markers");   // the found pose's 15 HumanEva markers, metres
  report["shape_fit"] = tracked.summary.at("shape_fit");
  report["height_m"] = stature_m(skeleton.skeleton, body, channels);
  report["videos"] = nlohmann::json::array();
  for (const auto& v : job.videos) report["videos"].push_back(v.string());
  report["outputs"] = {"skeleton.bvh", "pose.json", "body.yaml", "init.json"};
  for (std::size_t v = 0; v < job.videos.size(); ++v) report["outputs"].push_back(fmt::format("overlay_cam{}.png", v + 1));
  report["ms"] = {{"keypoints", report.value("detect_ms", 0.0)},
                  {"fit", report.value("ms", 0.0)},
                  {"total", ms_since(t0)}};
  report.erase("detect_ms");
  write_file_atomic(out / "init.json", [&](std::ostream& s) { s << report.dump(2) << '\n'; });
  fs::remove_all(work);
  folder.commit();
  return report;
}

void resolve_track_options(Manifest& manifest) {
  const auto base = manifest.path.parent_path();
  for (std::size_t i = 0; i < manifest.sequences.size(); ++i) {
    auto& spec = manifest.sequences[i];
    try {
      (void)run_options(spec.options);
      const auto resolve = [&](nlohmann::json& name, const char* key) {
        const fs::path p = (base / name.get<std::string>()).lexically_normal();
        if (std::error_code ec; !fs::is_regular_file(p, ec)) throw Error(fmt::format("{}: file not found: {}", key, p.string()));
        name = p.string();
        spec.more_inputs.push_back(p);
      };
      for (const char* key : {"config", "prior", "body"})
        if (spec.options.contains(key)) resolve(spec.options[key], key);
      if (const auto k = spec.options.find("keypoints");
          k != spec.options.end() && k->is_string() && *k != "detect" && *k != "none") {   // a folder, relative to the manifest
        const fs::path dir = (base / k->get<std::string>()).lexically_normal();
        if (!is_folder(dir)) throw Error(fmt::format("keypoints: not a folder: {}", dir.string()));
        *k = dir.string();
      }
      if (spec.options.contains("init-poses"))
        for (auto& name : spec.options["init-poses"]) {   // BVH files, relative to the manifest
          const fs::path file = (base / name.get<std::string>()).lexically_normal();
          if (std::error_code ec; !fs::is_regular_file(file, ec)) throw Error(fmt::format("init-poses: file not found: {}", file.string()));
          spec.more_inputs.push_back(file);
          name = file.string();
        }
      if (spec.options.contains("background"))
        for (auto& name : spec.options["background"]) {   // FILE or FILE:A:B, relative to the manifest
          const std::string entry = (base / name.get<std::string>()).lexically_normal().string();
          const fs::path file = scene_source(entry).first;
          if (std::error_code ec; !fs::is_regular_file(file, ec)) throw Error(fmt::format("background: file not found: {}", file.string()));
          spec.more_inputs.push_back(file);
          name = entry;
        }
      std::error_code ec;
      if (const auto truth = default_truth(spec); !spec.truth && fs::is_regular_file(truth, ec)) spec.truth = truth;
    } catch (const Error& e) {
      throw Error(fmt::format("{}: sequences[{}] ({}).options.{}", manifest.path.string(), i, spec.name, e.what()));
    }
  }
}

SequenceOutcome run_track_sequence(const SequenceSpec& spec, const std::optional<Checkpoint>& resume, CheckpointSink& sink) {
  TrackJob job;
  static_cast<RunOptions&>(job) = run_options(spec.options);
  job.name = spec.name;
  job.videos = spec.videos;
  job.calib = spec.calib;
  if (spec.init_file.empty()) job.init_skeleton = spec.skeleton.value_or(fs::path());
  else job.init = initial_pose(spec, job.options.body);
  job.frames = spec.frames;
  job.truth = spec.truth;
  // search-from-truth takes the true motion from a BVH ground truth.
  if (job.options.search_from_truth && spec.truth && spec.truth->extension() == ".bvh") job.truth_motion = *spec.truth;
  return track_sequence(job, spec.out_dir, resume, sink, false).outcome;
}

}  // namespace hypotrack::batch
