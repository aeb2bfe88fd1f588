#include "hypotrack/track/track_bench.hpp"

#include <chrono>
#include <fmt/format.h>
#include <optional>

#include "hypotrack/io/bvh.hpp"
#include "hypotrack/io/frames.hpp"
#include "hypotrack/synth/synth.hpp"
#include "hypotrack/util/paths.hpp"
#include "hypotrack/util/temp_folder.hpp"
#include "hypotrack/keypoints/detector.hpp"
#include "hypotrack/render/workload.hpp"
#include "hypotrack/track/track_output.hpp"
#include "hypotrack/util/error.hpp"
#include "hypotrack/util/limits.hpp"

namespace hypotrack {

void TrackBenchOptions::validate() const {
  if (views < 1) throw Error(fmt::format("bench --track: views {} must be at least 1", views));
  check_limit("bench --track: views", views, kMaxViews);
  if (size.width < 16 || size.height < 16 || size.width > 4096 || size.height > 4096)
    throw Error(fmt::format("bench --track: size {}x{} must be 16 to 4096 per side", size.width, size.height));
  if (frames < 2) throw Error(fmt::format("bench --track: frames {} must be at least 2 (one given, one searched)", frames));
  if (first < 0 || step < 1) throw Error(fmt::format("bench --track: first {} and step {} must be >= 0 and >= 1", first, step));
  if (empty_frames < 1) throw Error(fmt::format("bench --track: empty_frames {} must be at least 1", empty_frames));
  check_limit("bench --track: frames", frames, kMaxFrames);
  // Every view's frames are rendered first and held, 3 bytes a pixel.
  check_memory(fmt::format("bench --track: {} frames of {} views at {}x{}", frames + empty_frames, views, size.width, size.height),
               static_cast<double>(frames + empty_frames) * views * size.width * size.height * 3.0);
  if (keypoints != "detect" && keypoints != "none")
    throw Error(fmt::format("bench --track: keypoints '{}': give detect or none (a folder of keypoints belongs to a real clip)",
                            keypoints));
  parse_movenet_model(keypoint_model);
  tracker.validate();
}

nlohmann::json bench_track(const TrackBenchOptions& o) {
  o.validate();
  const std::filesystem::path motion_path = default_motion_path();
  const BvhFile walk = read_bvh(motion_path);
  const int last = o.first + (o.frames - 1) * o.step;
  if (last >= walk.motion.frame_count)
    throw Error(fmt::format("bench --track: frames {} to {} are past the end of {} ({} frames)", o.first, last,
                            motion_path.string(), walk.motion.frame_count));

  // The sequence as `synth` makes it for a user: the MakeHuman body driven by the walk, views on
  // a ring, a real photograph behind, sensor noise, written as MP4 and read back.
  TempFolder scratch(std::filesystem::temp_directory_path() / "hypotrack-bench-track");
  SynthOptions so;
  so.bvh = motion_path;
  so.out = scratch.path() / "synth";
  so.frames = fmt::format("{}:{}:{}", o.first, last + 1, o.step);
  so.cameras = o.views;
  so.width = o.size.width;
  so.height = o.size.height;
  so.background = (data_dir() / "frames/pose2sim_cam01_f030.jpg").string();
  so.noise = 2.0;
  so.empty_frames = o.empty_frames;
  run_synth(so);
  const BvhFile truth = read_bvh(so.out / "truth.bvh");
  const BodyModel body = build_body_model(truth.skeleton);
  std::vector<std::filesystem::path> videos;
  for (int v = 0; v < o.views; ++v) videos.push_back(so.out / fmt::format("cam{}.mp4", v + 1));
  const std::vector<Camera> cameras = cameras_for_videos(so.out / "calib.yaml", videos);
  std::vector<std::vector<cv::Mat>> images(static_cast<std::size_t>(o.frames));
  std::vector<std::vector<cv::Mat>> empty(cameras.size());
  {
    MultiViewReader reader(videos);
    std::vector<cv::Mat> frames;
    for (int index = 0; reader.read(frames, index);) {
      if (index < o.empty_frames) {
        for (std::size_t v = 0; v < frames.size(); ++v) empty[v].push_back(frames[v].clone());
      } else if (index - o.empty_frames < o.frames) {
        for (const cv::Mat& f : frames) images[static_cast<std::size_t>(index - o.empty_frames)].push_back(f.clone());
      }
    }
  }

  InitialPose init;
  init.skeleton = select_frames(truth, o.empty_frames, o.empty_frames, 1, so.out / "truth.bvh");
  const auto first = truth.motion.frame(o.empty_frames);
  init.frame.assign(first.begin(), first.end());
  init.source = fmt::format("{}:{}", motion_path.filename().string(), o.first);
  Tracker tracker(init, cameras, o.tracker);
  tracker.initialise_background(empty, BackgroundInit::Mean);
  std::optional<KeypointDetector> detector;
  if (o.keypoints == "detect") {
    DetectorOptions options{parse_movenet_model(o.keypoint_model)};
    options.views = o.views;
    detector.emplace(options);
  }

  double keypoints = 0, observe = 0, render = 0, search = 0, appearance = 0, total = 0, error = 0;
  long long hypotheses = 0, rendered = 0;
  int lost = 0;
  for (int f = 0; f < o.frames; ++f) {
    const std::vector<cv::Mat>& frames = images[static_cast<std::size_t>(f)];
    double keypoint_ms = 0;
    if (detector) {
      const auto k0 = std::chrono::steady_clock::now();
      std::vector<KeypointFrame> found;
      for (KeypointSet& person : detect_about_estimate(*detector, tracker, frames)) found.push_back(KeypointFrame{{person}});
      tracker.set_keypoints(found);
      keypoint_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - k0).count();
    }
    const FrameRecord r = tracker.track(frames, f);
    error += mpjpe_mm(r.markers, humaneva_markers(truth.skeleton, body, truth.motion.frame(o.empty_frames + f)));
    if (f == 0) continue;   // the given pose: no search to time
    keypoints += keypoint_ms;
    total += keypoint_ms;
    observe += r.observe_ms;
    render += r.render_ms;
    search += r.search_ms;
    appearance += r.appearance_ms;
    total += r.total_ms;
    hypotheses += r.search.evaluations;
    rendered += r.rendered_hypotheses;
    if (r.lost) ++lost;
  }
  const double searched = o.frames - 1;
  const cv::Size work = tracker.observer(0).work_size();
  return {{"views", o.views},
          {"size", {o.size.width, o.size.height}},
          {"work_size", {work.width, work.height}},
          {"coarse_work_size", coarse_size_json(tracker)},
          {"frames_searched", o.frames - 1},
          {"motion", fmt::format("{} frames {}:{}:{}", motion_path.filename().string(), o.first, last + 1, o.step)},
          {"optimizer", o.tracker.optimizer},
          {"optimizer_options", o.tracker.optimizer_options},
          {"config", o.tracker.config.string()},
          {"device", tracker.device()},
          {"frames_per_second", total > 0 ? 1000.0 * searched / total : 0.0},
          {"hypotheses_per_second", total > 0 ? 1000.0 * static_cast<double>(hypotheses) / total : 0.0},
          {"hypotheses_per_frame", static_cast<double>(hypotheses) / searched},
          {"rendered_per_frame", static_cast<double>(rendered) / searched},
          {"lost_frames", lost},
          {"keypoints", o.keypoints},
          {"keypoint_model", o.keypoint_model},
          {"ms_per_frame",
           {{"keypoints", keypoints / searched},
            {"observation", observe / searched},
            {"rendering", render / searched},
            {"host_search", search / searched},
            {"appearance", appearance / searched},
            {"other", (total - keypoints - observe - render - search - appearance) / searched},
            {"total", total / searched}}},
          {"mpjpe_mm", error / o.frames},
          {"peak_rss_mib", peak_rss_mib()}};
}

}  // namespace hypotrack
