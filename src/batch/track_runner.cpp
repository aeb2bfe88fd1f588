#include "hypotrack/batch/track_runner.hpp"

#include <fmt/format.h>
#include <algorithm>
#include <fstream>
#include <iostream>
#include <map>
#include <optional>
#include <span>
#include <sstream>

#include "hypotrack/batch/checkpoint.hpp"
#include "hypotrack/eval/eval.hpp"
#include "hypotrack/io/bvh.hpp"
#include "hypotrack/io/frames.hpp"
#include "hypotrack/observe/observer.hpp"
#include "hypotrack/track/track_output.hpp"
#include "hypotrack/util/atomic_file.hpp"
#include "hypotrack/util/error.hpp"

namespace hypotrack::batch {
namespace fs = std::filesystem;
namespace {

template <typename T>
T get_as(const nlohmann::json& value, const std::string& key, const char* what) {
  try {
    return value.get<T>();
  } catch (const nlohmann::json::exception&) {
    throw Error(fmt::format("{}: expected {}", key, what));
  }
}

// `cameras: [cam1, 3]`: names or 1-based numbers (select_cameras), YAML's numbers as their text.
std::vector<std::string> camera_selection(const nlohmann::json& value, const std::string& key) {
  if (!value.is_array() || value.empty()) throw Error(fmt::format("{}: expected a list of camera names or numbers", key));
  std::vector<std::string> out;
  for (const auto& c : value) {
    if (c.is_string()) out.push_back(c.get<std::string>());
    else if (c.is_number_integer()) out.push_back(std::to_string(c.get<long long>()));
    else throw Error(fmt::format("{}: expected a list of camera names or numbers", key));
  }
  return out;
}

InitialPose initial_pose(const SequenceSpec& spec, const fs::path& body) {
  const fs::path skeleton = spec.skeleton.value_or(fs::path());
  if (spec.init_frame >= 0) return initial_pose_from_bvh(fmt::format("{}:{}", spec.init_file.string(), spec.init_frame), skeleton);
  return initial_pose_from_json(spec.init_file, skeleton, body);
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

// frames.jsonl read a line at a time from the start, so that the finishing pass holds one
// frame's record and never the whole motion (memory stays flat however long the sequence).
class RecordedFrames {
 public:
  explicit RecordedFrames(fs::path path) : path_(std::move(path)), in_(path_, std::ios::binary) {
    if (!in_) fail_at(path_, 0, "cannot read");
  }
  // The next line; nullopt at the end.
  std::optional<nlohmann::json> try_next() {
    std::string text;
    if (!std::getline(in_, text)) return std::nullopt;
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

// overlay_cam<K>.mp4 from the recorded poses: the videos decoded again, each view's working image
// from a fresh observer with the tracker's options (undistort and downscale do not depend on the
// background), the model's labels rendered by the tracker.
// A corrupt frame (on-bad-frame predict) is observed in no view: its overlays show the frame
// before with the predicted pose, as track's do.
void write_overlays(Tracker& tracker, const std::vector<Camera>& cameras, const SequenceSpec& spec, const TrackRunOptions& options,
                    int frames_recorded, RecordedFrames& recorded, double fps) {
  const int V = tracker.views();
  std::vector<std::unique_ptr<ViewObserver>> observers;
  std::vector<cv::VideoWriter> writers;
  for (int v = 0; v < V; ++v) {
    ObserverOptions observe = tracker.observer(v).options();
    observe.edges = false;
    observers.push_back(std::make_unique<ViewObserver>(cameras[static_cast<std::size_t>(v)], observe));
    const auto path = spec.out_dir / fmt::format("overlay_cam{}.mp4", v + 1);
    // FFmpeg alone: OpenCV's fallbacks would read a '%' in the path as an image pattern.
    writers.emplace_back(path.string(), cv::CAP_FFMPEG, cv::VideoWriter::fourcc('m', 'p', '4', 'v'), fps,
                         observers.back()->work_size());
    if (!writers.back().isOpened()) throw Error(fmt::format("{}: cannot open the overlay video for writing", path.string()));
  }
  MultiViewReader reader(spec.videos, spec.frames, options.on_bad_frame == "predict");
  std::vector<cv::Mat> frames;
  int index = 0;
  for (int k = 0; k < frames_recorded && reader.read(frames, index); ++k) {
    const std::vector<cv::Mat> labels = tracker.labels(channels_of(recorded.next(), tracker));
    const bool corrupt = std::any_of(frames.begin(), frames.end(), [](const cv::Mat& f) { return f.empty(); });
    for (int v = 0; v < V; ++v) {
      auto& observer = *observers[static_cast<std::size_t>(v)];
      if (!corrupt) {
        if (!observer.background().initialised())
          observer.initialise_background(std::span<const cv::Mat>(&frames[static_cast<std::size_t>(v)], 1), BackgroundInit::Mean);
        observer.observe(frames[static_cast<std::size_t>(v)]);
      }
      writers[static_cast<std::size_t>(v)].write(overlay_image(observer.working_image(), labels[static_cast<std::size_t>(v)]));
    }
  }
  for (auto& w : writers) w.release();
  // VideoWriter reports no write errors (a full disk): read each overlay back.
  for (int v = 0; v < V; ++v) {
    const auto path = spec.out_dir / fmt::format("overlay_cam{}.mp4", v + 1);
    try {
      if (probe_video(path).frame_count == frames_recorded) continue;
    } catch (const Error&) {
    }
    fail_at(path, 0, "write failed (the overlay video does not read back)");
  }
}

// Ground truth unless the manifest names it: synth's markers.jsonl beside the first video.
fs::path default_truth(const SequenceSpec& spec) { return spec.videos.front().parent_path() / "markers.jsonl"; }

// Per-frame MPJPE against the ground truth (markers, or a BVH whose frame k is video frame k),
// over the tracked frames.
std::optional<EvalResult> evaluate_against_truth(const SequenceSpec& spec) {
  if (!spec.truth) return std::nullopt;
  const auto& truth_path = *spec.truth;
  MarkerSequence truth =
      truth_path.extension() == ".bvh" ? bvh_marker_sequence(read_bvh(truth_path), truth_path.string()) : read_marker_sequence(truth_path);
  const MarkerSequence estimate = read_marker_sequence(spec.out_dir / "frames.jsonl");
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

}  // namespace

TrackRunOptions track_run_options(const nlohmann::json& options) {
  if (!options.is_object()) throw Error("options: expected a map of track options");
  TrackRunOptions o;
  TrackerOptions& t = o.tracker;
  for (const auto& [key, value] : options.items()) {
    if (key == "optimizer") t.optimizer = get_as<std::string>(value, key, "c2f, apf, condensation or pso");
    else if (key == "optimizer-options") {
      if (!value.is_object()) throw Error(fmt::format("{}: expected a map of the optimiser's Options fields", key));
      t.optimizer_options = value;
    } else if (key == "hypotheses") t.hypotheses = get_as<int>(value, key, "an integer");
    else if (key == "work-size") t.work_size = parse_work_size(get_as<std::string>(value, key, "\"WxH\""), key);
    else if (key == "coarse-work-size") t.coarse_work_size = parse_work_size(get_as<std::string>(value, key, "\"WxH\""), key);
    else if (key == "scale") t.scale = get_as<double>(value, key, "a number");
    else if (key == "backend") t.backend = get_as<std::string>(value, key, "auto, vulkan or embree");
    else if (key == "validation") t.validation = get_as<bool>(value, key, "true or false");
    else if (key == "config") t.config = get_as<std::string>(value, key, "a file name");
    else if (key == "prior") t.prior = get_as<std::string>(value, key, "a file name");
    else if (key == "body") t.body = get_as<std::string>(value, key, "a file name");
    else if (key == "seed") t.seed = get_as<std::uint64_t>(value, key, "a non-negative integer");
    else if (key == "background-frames") t.background_frames = get_as<int>(value, key, "an integer");
    else if (key == "empty-frames") t.empty_frames = get_as<int>(value, key, "an integer");
    else if (key == "cameras") o.cameras = camera_selection(value, key);
    else if (key == "background") {
      if (!value.is_array() || value.empty()) throw Error(fmt::format("{}: expected a list of file names, one per video", key));
      t.background.clear();
      for (const auto& f : value) t.background.push_back(get_as<std::string>(f, key, "a list of file names, one per video"));
    }
    else if (key == "overlays") o.overlays = get_as<bool>(value, key, "true or false");
    else if (key == "on-bad-frame") {
      o.on_bad_frame = get_as<std::string>(value, key, "stop or predict");
      if (o.on_bad_frame != "stop" && o.on_bad_frame != "predict")
        throw Error(fmt::format("{}: '{}' is not one of stop, predict", key, o.on_bad_frame));
    }
    else if (key == "max-error-mm") {
      o.max_error_mm = get_as<double>(value, key, "a number of millimetres");
      if (!(o.max_error_mm > 0)) throw Error(fmt::format("{}: must be > 0", key));
    }
    else
      throw Error(fmt::format("{}: unknown option (expected optimizer, optimizer-options, hypotheses, work-size, coarse-work-size, scale, backend, "
                              "validation, config, prior, body, seed, background-frames, empty-frames, background, cameras, overlays, max-error-mm, on-bad-frame)",
                              key));
  }
  if (!t.background.empty()) t.foreground_threshold = TrackerOptions::k_scene_foreground_threshold;   // as track's default
  t.validate();
  return o;
}

void resolve_track_options(Manifest& manifest) {
  const auto base = manifest.path.parent_path();
  for (std::size_t i = 0; i < manifest.sequences.size(); ++i) {
    auto& spec = manifest.sequences[i];
    try {
      (void)track_run_options(spec.options);
      const auto resolve = [&](nlohmann::json& name, const char* key) {
        const fs::path p = (base / name.get<std::string>()).lexically_normal();
        if (!fs::is_regular_file(p)) throw Error(fmt::format("{}: file not found: {}", key, p.string()));
        name = p.string();
        spec.more_inputs.push_back(p);
      };
      for (const char* key : {"config", "prior", "body"})
        if (spec.options.contains(key)) resolve(spec.options[key], key);
      if (spec.options.contains("background"))
        for (auto& name : spec.options["background"]) {   // FILE or FILE:A:B, relative to the manifest
          const std::string entry = (base / name.get<std::string>()).lexically_normal().string();
          const fs::path file = scene_source(entry).first;
          if (!fs::is_regular_file(file)) throw Error(fmt::format("background: file not found: {}", file.string()));
          spec.more_inputs.push_back(file);
          name = entry;
        }
      if (const auto truth = default_truth(spec); !spec.truth && fs::is_regular_file(truth)) spec.truth = truth;
    } catch (const Error& e) {
      throw Error(fmt::format("{}: sequences[{}] ({}).options.{}", manifest.path.string(), i, spec.name, e.what()));
    }
  }
}

SequenceOutcome run_track_sequence(const SequenceSpec& spec, const std::optional<Checkpoint>& resume, CheckpointSink& sink) {
  const TrackRunOptions options = track_run_options(spec.options);
  const std::vector<Camera> cameras = cameras_for_videos(spec.calib, spec.videos, options.cameras);
  const VideoInfo info = probe_video(spec.videos.front());
  const int total = static_cast<int>(frame_indices(spec.frames, info.frame_count, "frames").size());
  InitialPose init = initial_pose(spec, options.tracker.body);
  const std::string init_source = init.source;
  Tracker tracker(std::move(init), cameras, options.tracker);

  FrameRange rest = spec.frames;
  int done = 0;
  auto corrupt_frames = nlohmann::json::array();
  if (resume) {
    tracker.restore(resume->state.at("tracker"));
    done = resume->state.at("frames").get<int>();
    corrupt_frames = resume->state.value("corrupt_frames", nlohmann::json::array());
    rest.start = resume->next_frame;
  } else {
    learn_background(tracker, spec.videos, options.tracker, info.frame_count, "empty-frames");
  }
  const auto jsonl_path = spec.out_dir / "frames.jsonl";
  std::ofstream jsonl(jsonl_path, std::ios::binary | std::ios::app);
  if (!jsonl) fail_at(jsonl_path, 0, "cannot open for writing");
  const auto flush = [&] {
    jsonl.flush();
    if (!jsonl) fail_at(jsonl_path, 0, "write failed");
  };
  // What a checkpoint's background blobs view: each view's model where the tracker keeps it.
  std::vector<BackgroundModel::ByteParts> models(static_cast<std::size_t>(tracker.views()));
  const auto state = [&] {
    CheckpointState s{{{"frames", done}, {"tracker", tracker.state(false)}, {"corrupt_frames", corrupt_frames}}, {}};
    auto& backgrounds = s.json["tracker"]["backgrounds"];
    for (std::size_t v = 0; v < models.size(); ++v) {
      models[v] = tracker.observer(static_cast<int>(v)).background().byte_parts();
      const auto parts = models[v].spans();
      s.blobs.emplace_back(parts.begin(), parts.end());
      backgrounds.push_back({{"$ref", v}});
    }
    return s;
  };
  // A resume past the last frame (the last checkpoint came after it) tracks nothing more.
  if (rest.stop < 0 || rest.start < rest.stop) {
    MultiViewReader reader(spec.videos, rest, options.on_bad_frame == "predict");
    std::vector<cv::Mat> frames;
    int index = 0;
    while (reader.read(frames, index)) {
      const auto corrupt = std::find_if(frames.begin(), frames.end(), [](const cv::Mat& f) { return f.empty(); });
      if (corrupt != frames.end()) {
        const auto& video = spec.videos[static_cast<std::size_t>(corrupt - frames.begin())];
        std::cerr << fmt::format("hypotrack: warning: {}: {}: frame {}: cannot decode (a corrupt frame); predicted from the "
                                 "frames before (on-bad-frame predict)\n", spec.name, video.string(), index);
        corrupt_frames.push_back({{"frame", index}, {"video", video.string()}});
      }
      const FrameRecord record = corrupt != frames.end() ? tracker.predict(index) : tracker.track(frames, index);
      if (!resume && done == 0 && tracker.median_start())
        if (const std::string w = median_start_warning(record, tracker); !w.empty())
          std::cerr << fmt::format("hypotrack: warning: {}: {}\n", spec.name, w);
      nlohmann::json line = record.to_json(tracker.search_space());
      line.erase("ms");   // timings differ run to run: they would break byte-identical resumes
      jsonl << line.dump() << '\n';
      ++done;
      sink.frame_done(done - 1, total);
      fault_point("frame");
      if (sink.due()) {
        flush();
        sink.save(index + spec.frames.step, state);
      }
    }
  }
  flush();
  jsonl.close();

  // Everything else from frames.jsonl, read a line at a time (a pass to count, one for the BVH,
  // one for the overlays): what stays in memory does not grow with the sequence.
  const double fps = (info.fps > 0 ? info.fps : 30.0) / spec.frames.step;
  BvhFile motion = tracker.skeleton_file();
  motion.motion.frame_time = 1.0 / fps;
  motion.motion.values.clear();
  int recorded = 0;
  long long hypotheses = 0;
  {
    RecordedFrames lines(jsonl_path);
    for (auto line = lines.try_next(); line; line = lines.try_next(), ++recorded) hypotheses += line->at("hypotheses").get<long long>();
  }
  if (recorded == 0) throw Error(fmt::format("{}: no frames tracked in {}", spec.videos.front().string(), spec.frames.to_string()));
  {
    RecordedFrames lines(jsonl_path);
    write_bvh(spec.out_dir / "motion.bvh", motion, recorded, [&](int, std::span<double> values) {
      const auto channels = channels_of(lines.next(), tracker);
      std::copy(channels.begin(), channels.end(), values.begin());
    });
  }
  if (options.overlays) {
    RecordedFrames lines(jsonl_path);
    write_overlays(tracker, cameras, spec, options, recorded, lines, fps);
  }

  const auto& t = options.tracker;
  nlohmann::json summary = {{"frames", recorded},
                            {"corrupt_frames", corrupt_frames},
                            {"views", tracker.views()},
                            {"cameras", camera_names(cameras)},
                            {"frame_range", spec.frames.to_string()},
                            {"init", init_source},
                            {"body", t.body.empty() ? nlohmann::json(nullptr) : nlohmann::json(t.body.string())},
                            {"optimizer", t.optimizer},
                            {"optimizer_options", t.optimizer_options},
                            {"hypotheses_option", t.hypotheses},
                            {"seed", t.seed},
                            {"empty_frames", t.empty_frames},
                            {"background", paths_json(t.background)},
                            {"backend", t.backend},
                            {"work_size", {tracker.observer(0).work_size().width, tracker.observer(0).work_size().height}},
                            {"coarse_work_size", coarse_size_json(tracker)},
                            {"hypotheses", hypotheses},
                            {"outputs", nlohmann::json::array({"motion.bvh", "frames.jsonl", "summary.json"})}};
  if (options.overlays)
    for (int v = 0; v < tracker.views(); ++v) summary["outputs"].push_back(fmt::format("overlay_cam{}.mp4", v + 1));
  SequenceOutcome outcome{recorded, {}, nullptr};
  if (const auto eval = evaluate_against_truth(spec)) {
    outcome.error = {{"truth", spec.truth->string()},
                     {"mpjpe_mm", eval->mpjpe_mm},
                     {"pa_mpjpe_mm", eval->pa_mpjpe_mm},
                     {"pck_50mm", eval->pck_50mm}};
    summary["error"] = outcome.error;
    outcome.error_mm = eval->per_frame_mm;
    for (std::size_t k = 0; options.max_error_mm > 0 && k < eval->per_frame_mm.size(); ++k)
      if (eval->per_frame_mm[k] > options.max_error_mm)
        throw Error(fmt::format("lost track: frame {} is {:.0f} mm from the ground truth (max-error-mm {})", eval->frames[k],
                                eval->per_frame_mm[k], options.max_error_mm));
  }
  write_file_atomic(spec.out_dir / "summary.json", [&](std::ostream& s) { s << summary.dump(2) << '\n'; });
  return outcome;
}

}  // namespace hypotrack::batch
