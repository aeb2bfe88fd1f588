#include "hypotrack/track/track_bench.hpp"

#include <chrono>
#include <fmt/format.h>
#include <optional>

#include "hypotrack/io/bvh.hpp"
#include "hypotrack/keypoints/detector.hpp"
#include "hypotrack/likelihood/synthetic.hpp"
#include "hypotrack/render/framing.hpp"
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
  const BvhFile truth = select_frames(walk, o.first, last, o.step, motion_path);
  const BodyModel body = build_body_model(walk.skeleton);

  // The synthetic sequence, as tests/track/synthetic_sequence.hpp makes it: cameras around the walker.
  std::vector<Camera> cameras;
  for (int v = 0; v < o.views; ++v) {
    Camera c = front_camera(walk.skeleton, body, truth.motion.frame(o.frames / 2), o.size.width, o.size.height, 0.7, 4.0,
                            0.4 + v * 1.5708);
    c.name = fmt::format("cam{}", v + 1);
    cameras.push_back(c);
  }
  RendererOptions ro;
  ro.backend = "embree";
  const auto synth_renderer = make_renderer(ro);
  std::vector<std::vector<cv::Mat>> images(static_cast<std::size_t>(o.frames));
  std::vector<std::vector<cv::Mat>> empty(cameras.size());
  for (int f = 0; f < o.frames; ++f) {
    SyntheticFrames s = render_synthetic_frames(*synth_renderer, walk.skeleton, body, truth.motion.frame(f), cameras);
    if (f == 0)
      for (std::size_t v = 0; v < cameras.size(); ++v)
        for (int k = 0; k < o.empty_frames; ++k) empty[v].push_back(s.empty_frames[v][static_cast<std::size_t>(k) % s.empty_frames[v].size()]);
    images[static_cast<std::size_t>(f)] = std::move(s.images);
  }

  InitialPose init;
  init.skeleton = select_frames(truth, 0, 0, 1, motion_path);
  const auto first = truth.motion.frame(0);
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
    error += mpjpe_mm(r.markers, humaneva_markers(walk.skeleton, body, truth.motion.frame(f)));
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
