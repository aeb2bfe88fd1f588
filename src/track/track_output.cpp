#include "hypotrack/track/track_output.hpp"

#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <fmt/format.h>
#include <fstream>
#include <iostream>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "hypotrack/io/bvh.hpp"
#include "hypotrack/io/calibration.hpp"
#include "hypotrack/util/atomic_file.hpp"
#include "hypotrack/util/error.hpp"

namespace hypotrack {
namespace {

using Clock = std::chrono::steady_clock;

std::vector<Camera> load_cameras(const std::filesystem::path& path) {
  const std::string ext = path.extension().string();
  if (ext == ".yaml" || ext == ".yml" || ext == ".json") return read_calibration(path);
  return import_qualisys(path);
}

cv::Vec3b part_colour(int part) {
  const double hue = std::fmod(part * 0.38196601125, 1.0) * 180.0;   // golden-ratio hues (OpenCV H in [0, 180))
  cv::Mat hsv(1, 1, CV_8UC3, cv::Scalar(hue, 200, 255)), bgr;
  cv::cvtColor(hsv, bgr, cv::COLOR_HSV2BGR);
  return bgr.at<cv::Vec3b>(0, 0);
}

std::string clock_text(double seconds) {
  const auto s = static_cast<long>(std::lround(std::max(0.0, seconds)));
  return fmt::format("{:02}:{:02}", s / 60, s % 60);
}

// frame, frames/s, hypotheses/s, ETA; one line per frame, rewritten in place on a terminal.
class ProgressBar {
public:
  ProgressBar(bool on, int total) : on_(on), total_(total), tty_(::isatty(STDERR_FILENO) != 0) {}
  void update(int done, int frame, double seconds, long long hypotheses) {
    if (!on_) return;
    const double fps = seconds > 0 ? done / seconds : 0.0;
    const double hps = seconds > 0 ? static_cast<double>(hypotheses) / seconds : 0.0;
    const int width = 24;
    const int filled = total_ > 0 ? std::min(width, done * width / total_) : 0;
    const std::string bar = std::string(static_cast<std::size_t>(filled), '#') + std::string(static_cast<std::size_t>(width - filled), '.');
    const std::string eta = total_ > 0 && fps > 0 ? clock_text((total_ - done) / fps) : "--:--";
    std::cerr << fmt::format("{}track [{}] {}/{} frame {} {:.2f} frames/s {:.0f} hyp/s ETA {}", tty_ ? "\r" : "", bar,
                             done, total_ > 0 ? std::to_string(total_) : "?", frame, fps, hps, eta)
              << (tty_ ? "" : "\n") << std::flush;
  }
  void end() {
    if (on_ && tty_) std::cerr << "\n";
  }

private:
  bool on_;
  int total_;
  bool tty_;
};

// How many frames of the range the videos hold (the shortest source's count).
int frames_in_range(const FrameRange& range, int frame_count) {
  const int stop = range.stop < 0 ? frame_count : std::min(range.stop, frame_count);
  return stop > range.start ? (stop - range.start + range.step - 1) / range.step : 0;
}

// Resident set size now, MiB (Linux /proc/self/statm: pages).
double current_rss_mib() {
  std::ifstream statm("/proc/self/statm");
  long pages = 0, resident = 0;
  statm >> pages >> resident;
  return static_cast<double>(resident) * static_cast<double>(::sysconf(_SC_PAGESIZE)) / (1024.0 * 1024.0);
}

// Views that lost the person: a warning on stderr when one does (and a note when it finds them
// again), and the frames each sat out for summary.json.
class LostViews {
public:
  explicit LostViews(const std::vector<Camera>& cameras) : cameras_(cameras), frames_(cameras.size()), lost_(cameras.size(), 0) {}
  void update(const FrameRecord& record, double threshold) {
    for (std::size_t v = 0; v < cameras_.size(); ++v) {
      const bool now =
          std::find(record.lost_views.begin(), record.lost_views.end(), static_cast<int>(v)) != record.lost_views.end();
      if (now && !lost_[v])
        std::cerr << fmt::format("track: warning: frame {}: camera {} ('{}') has lost the person (mean foreground {:.3f} "
                                 "under the model, below {}); tracking on with {} of {} views\n",
                                 record.frame, v + 1, cameras_[v].name, record.view_foreground[v], threshold,
                                 record.views_used, cameras_.size());
      else if (!now && lost_[v])
        std::cerr << fmt::format("track: frame {}: camera {} ('{}') sees the person again\n", record.frame, v + 1,
                                 cameras_[v].name);
      if (now) frames_[v].push_back(record.frame);
      lost_[v] = now ? 1 : 0;
    }
  }
  nlohmann::json to_json() const {
    nlohmann::json out = nlohmann::json::array();
    for (std::size_t v = 0; v < cameras_.size(); ++v)
      if (!frames_[v].empty())
        out.push_back({{"view", fmt::format("cam{}", v + 1)}, {"name", cameras_[v].name}, {"frames", frames_[v]}});
    return out;
  }

private:
  const std::vector<Camera>& cameras_;
  std::vector<std::vector<int>> frames_;
  std::vector<char> lost_;
};

}  // namespace

double peak_rss_mib() {
  rusage usage{};
  ::getrusage(RUSAGE_SELF, &usage);
  return static_cast<double>(usage.ru_maxrss) / 1024.0;   // Linux: KiB
}

nlohmann::json camera_names(const std::vector<Camera>& cameras) {
  nlohmann::json names = nlohmann::json::array();
  for (const Camera& c : cameras) names.push_back(c.name);
  return names;
}

nlohmann::json paths_json(std::span<const std::filesystem::path> paths) {
  if (paths.empty()) return nullptr;
  nlohmann::json out = nlohmann::json::array();
  for (const auto& p : paths) out.push_back(p.string());
  return out;
}

std::vector<Camera> select_cameras(std::vector<Camera> cameras, std::span<const std::string> selection,
                                   const std::filesystem::path& calib) {
  if (selection.empty()) return cameras;
  std::vector<Camera> out;
  std::vector<bool> taken(cameras.size(), false);
  for (const std::string& entry : selection) {
    std::size_t k = cameras.size();
    for (std::size_t c = 0; c < cameras.size() && k == cameras.size(); ++c)
      if (cameras[c].name == entry) k = c;
    int number = 0;
    const auto [end, ec] = std::from_chars(entry.data(), entry.data() + entry.size(), number);
    if (k == cameras.size() && ec == std::errc() && end == entry.data() + entry.size() && number >= 1 &&
        static_cast<std::size_t>(number) <= cameras.size())
      k = static_cast<std::size_t>(number - 1);
    if (k == cameras.size()) {
      std::string names;
      for (const Camera& c : cameras) names += (names.empty() ? "" : ", ") + c.name;
      throw Error(fmt::format("{}: no camera '{}' (its cameras: {}; or a number 1 to {})", calib.string(), entry, names,
                              cameras.size()));
    }
    if (taken[k]) throw Error(fmt::format("{}: camera '{}' is selected twice", calib.string(), cameras[k].name));
    taken[k] = true;
    out.push_back(cameras[k]);
  }
  return out;
}

std::vector<Camera> cameras_for_videos(const std::filesystem::path& calib, const std::vector<std::filesystem::path>& videos,
                                       std::span<const std::string> selection) {
  std::vector<Camera> cameras = select_cameras(load_cameras(calib), selection, calib);
  if (videos.size() != cameras.size())
    throw Error(selection.empty()
                    ? fmt::format("{}: the calibration has {} cameras but {} videos were given", calib.string(),
                                  cameras.size(), videos.size())
                    : fmt::format("{}: {} camera{} selected but {} videos were given", calib.string(), cameras.size(),
                                  cameras.size() == 1 ? "" : "s", videos.size()));
  int length = -1;
  for (std::size_t v = 0; v < videos.size(); ++v) {
    const VideoInfo info = probe_video(videos[v]);
    if (length >= 0 && info.frame_count != length)
      throw Error(fmt::format("{}: {} frames, but {} has {}", videos[v].string(), info.frame_count, videos[0].string(),
                              length));
    length = info.frame_count;
    fit_to_video(cameras[v], info.width, info.height, videos[v].string());
  }
  return cameras;
}

cv::Mat overlay_image(const cv::Mat& image, const cv::Mat& labels) {
  cv::Mat out = image.clone();
  const int W = labels.cols, H = labels.rows;
  const auto label = [&](int x, int y) { return x < 0 || y < 0 || x >= W || y >= H ? 0u : static_cast<std::uint32_t>(labels.at<int>(y, x)); };
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const std::uint32_t l = label(x, y);
      if (l == kBackgroundLabel) continue;
      auto& px = out.at<cv::Vec3b>(y, x);
      const bool outline = label(x - 1, y) == 0 || label(x + 1, y) == 0 || label(x, y - 1) == 0 || label(x, y + 1) == 0;
      if (outline) {
        px = {0, 255, 255};   // the silhouette's outline in yellow
        continue;
      }
      const cv::Vec3b c = part_colour(label_part(l));
      for (int k = 0; k < 3; ++k) px[k] = static_cast<std::uint8_t>((px[k] + c[k]) / 2);
    }
  return out;
}

std::pair<std::filesystem::path, FrameRange> scene_source(const std::string& entry) {
  const auto colon = entry.find(':', entry.rfind('/') + 1);
  if (std::filesystem::exists(entry) || colon == std::string::npos) return {entry, FrameRange{}};
  return {entry.substr(0, colon), parse_frame_range(std::string_view(entry).substr(colon + 1))};
}

namespace {

// The frames of `reader` at `indices` (increasing), decoded in order; corrupt ones are skipped.
std::vector<cv::Mat> read_frames(VideoReader& reader, const std::vector<int>& indices) {
  std::vector<cv::Mat> out;
  cv::Mat frame;
  for (const int index : indices) {
    while (reader.next_index() <= index && reader.read(frame)) {}
    if (reader.next_index() == index + 1 && !frame.empty()) out.push_back(frame.clone());
  }
  return out;
}

}  // namespace

void learn_background(Tracker& tracker, const std::vector<std::filesystem::path>& videos, const TrackerOptions& options,
                      int frame_count, std::string_view empty_frames_name) {
  // One view at a time: the frames are held at the input size (25 of 1080 × 1920 are 155 MB).
  if (!options.background.empty()) {
    // The empty scene, per view: the mean of up to background_frames of its frames, evenly spread.
    if (options.background.size() != videos.size())
      throw Error(fmt::format("--background: {} empty-scene source{} for {} views (one per --video, in their order)",
                              options.background.size(), options.background.size() == 1 ? "" : "s", videos.size()));
    for (std::size_t v = 0; v < videos.size(); ++v) {
      const std::string entry = options.background[v].string();
      try {
        const auto [file, range] = scene_source(entry);
        VideoReader reader(file);
        const int count = reader.info().frame_count, stop = range.stop < 0 ? count : range.stop;
        if (stop > count) throw Error(fmt::format("the range runs to frame {}, but the source has {} frames", stop, count));
        std::vector<int> all;
        for (int k = range.start; k < stop; k += range.step) all.push_back(k);
        const std::size_t n = std::min(all.size(), static_cast<std::size_t>(options.background_frames));
        std::vector<int> wanted;
        for (std::size_t k = 0; k < n; ++k) wanted.push_back(all[k * all.size() / n]);
        const std::vector<cv::Mat> picked = read_frames(reader, wanted);
        if (picked.empty()) throw Error("no frames to learn the background from");
        tracker.initialise_background(static_cast<int>(v), picked, BackgroundInit::Mean);
      } catch (const Error& e) {
        throw Error(fmt::format("--background {}: {}", entry, e.what()));
      }
    }
    return;
  }
  const int empty = options.empty_frames;
  if (empty >= frame_count)
    throw Error(fmt::format("{} {}: the videos have only {} frames", empty_frames_name, empty, frame_count));
  // The leading empty frames, or every `every`-th frame of the clip for the median.
  const int every = empty > 0 ? 1 : std::max(1, frame_count / options.background_frames);
  std::vector<int> wanted;
  for (int k = 0; k < (empty > 0 ? empty : frame_count); k += every) wanted.push_back(k);
  for (std::size_t v = 0; v < videos.size(); ++v) {
    VideoReader reader(videos[v]);
    const std::vector<cv::Mat> picked = read_frames(reader, wanted);
    if (picked.empty()) throw Error(fmt::format("{}: no frames to learn the background from", videos[v].string()));
    tracker.initialise_background(static_cast<int>(v), picked, empty > 0 ? BackgroundInit::Mean : BackgroundInit::Median);
  }
}

std::string median_start_warning(const FrameRecord& first, const Tracker& tracker) {
  constexpr double kWeakForeground = 0.6;   // the synthetic clips with empty frames give 0.82–0.90
  std::string weak;
  for (int v = 0; v < tracker.views() && v < static_cast<int>(first.view_foreground.size()); ++v) {
    const double fg = first.view_foreground[static_cast<std::size_t>(v)];
    if (fg < kWeakForeground)
      weak += fmt::format("{}camera {} ('{}') {:.2f}", weak.empty() ? "" : ", ", v + 1, tracker.observer(v).camera().name, fg);
  }
  if (weak.empty()) return {};
  return fmt::format("at the first pose little of the model is foreground ({}; below {}): {} (docs/tracking-rounds.md, Round 11)",
                     weak, kWeakForeground, k_median_start_reason);
}

nlohmann::json run_track(const TrackJob& job) {
  const auto start = Clock::now();
  if (job.on_bad_frame != "stop" && job.on_bad_frame != "predict")
    throw Error(fmt::format("track: --on-bad-frame '{}' is not one of stop, predict", job.on_bad_frame));
  std::vector<Camera> cameras = cameras_for_videos(job.calib, job.videos, job.cameras);
  const int V = static_cast<int>(cameras.size());
  const VideoInfo info = probe_video(job.videos[0]);
  if (job.options.search_from_truth && job.truth.empty())
    throw Error("track: --search-from-truth starts each frame's search from the true pose: give it with --truth BVH");
  Tracker tracker(job.init, cameras, job.options);
  OutputFolder folder(job.out, "track", job.force);

  const auto bg_start = Clock::now();
  learn_background(tracker, job.videos, job.options, info.frame_count, "--empty-frames");
  const double background_ms = std::chrono::duration<double, std::milli>(Clock::now() - bg_start).count();

  BvhFile truth;
  if (!job.truth.empty()) {
    truth = read_bvh(job.truth);
    check_same_skeleton(tracker.skeleton(), truth.skeleton, job.truth.string(), "--truth");
  }
  MultiViewReader reader(job.videos, job.frames, job.on_bad_frame == "predict");
  const int total = frames_in_range(job.frames, info.frame_count);
  if (total == 0) throw Error(fmt::format("--frames {}: no frame of the videos ({} frames) in range", job.frames.to_string(), info.frame_count));
  const double fps = (info.fps > 0 ? info.fps : 30.0) / job.frames.step;
  std::vector<cv::VideoWriter> overlays;
  if (job.overlays)
    for (int v = 0; v < V; ++v) {
      const cv::Size size = tracker.observer(v).work_size();
      const auto path = folder.path() / fmt::format("overlay_cam{}.mp4", v + 1);
      overlays.emplace_back(path.string(), cv::VideoWriter::fourcc('m', 'p', '4', 'v'), fps, size);
      if (!overlays.back().isOpened()) throw Error(fmt::format("{}: cannot open the overlay video for writing", path.string()));
    }

  BvhFile motion = tracker.skeleton_file();
  motion.motion.frame_time = 1.0 / fps;
  motion.motion.values.clear();
  std::ofstream jsonl(folder.path() / "frames.jsonl", std::ios::binary);
  if (!jsonl) throw Error(fmt::format("{}: cannot write frames.jsonl", folder.path().string()));

  ProgressBar progress(job.progress, total);
  std::vector<cv::Mat> frames;
  int index = 0, done = 0;
  long long hypotheses = 0;
  double observe_ms = 0, render_ms = 0, search_ms = 0, appearance_ms = 0, output_ms = 0, frame_ms_max = 0;
  double rss_after_first = 0;   // against the RSS at the end: memory stays flat over the sequence
  LostViews lost(cameras);
  const auto loop_start = Clock::now();
  auto corrupt_frames = nlohmann::json::array();
  while (reader.read(frames, index)) {
    if (!job.truth.empty() && index >= truth.motion.frame_count)
      throw Error(fmt::format("{}: --truth has no frame {} ({} frames)", job.truth.string(), index, truth.motion.frame_count));
    const auto corrupt = std::find_if(frames.begin(), frames.end(), [](const cv::Mat& f) { return f.empty(); });
    if (corrupt != frames.end()) {
      const auto& video = job.videos[static_cast<std::size_t>(corrupt - frames.begin())];
      std::cerr << fmt::format("hypotrack: warning: {}: frame {}: cannot decode (a corrupt frame); predicted from the "
                               "frames before (--on-bad-frame predict)\n", video.string(), index);
      corrupt_frames.push_back({{"frame", index}, {"video", video.string()}});
    }
    const std::span<const double> true_pose = job.truth.empty() ? std::span<const double>{} : truth.motion.frame(index);
    const FrameRecord record = corrupt != frames.end() ? tracker.predict(index) : tracker.track(frames, index, true_pose);
    if (corrupt == frames.end()) lost.update(record, job.options.lost_view_foreground);   // a predicted frame sees nothing
    if (done == 0 && tracker.median_start())
      if (const std::string w = median_start_warning(record, tracker); !w.empty()) std::cerr << "track: warning: " << w << '\n';
    const auto out_start = Clock::now();
    jsonl << record.to_json(tracker.search_space()).dump() << '\n';
    motion.motion.values.insert(motion.motion.values.end(), record.channels.begin(), record.channels.end());
    if (job.overlays) {
      const std::vector<cv::Mat> labels = tracker.labels(record.channels);
      for (int v = 0; v < V; ++v) {
        const cv::Mat image = overlay_image(tracker.observer(v).working_image(), labels[static_cast<std::size_t>(v)]);
        overlays[static_cast<std::size_t>(v)].write(image);
        if (job.overlay_png) {
          const auto dir = folder.path() / fmt::format("overlay_cam{}", v + 1);
          create_output_folder(dir);
          write_image_atomic(dir / fmt::format("{:06}.png", index), image);
        }
      }
    }
    output_ms += std::chrono::duration<double, std::milli>(Clock::now() - out_start).count();
    if (++done == 1) rss_after_first = current_rss_mib();
    hypotheses += record.search.evaluations;
    observe_ms += record.observe_ms;
    render_ms += record.render_ms;
    search_ms += record.search_ms;
    appearance_ms += record.appearance_ms;
    frame_ms_max = std::max(frame_ms_max, record.total_ms);
    progress.update(done, index, std::chrono::duration<double>(Clock::now() - loop_start).count(), hypotheses);
  }
  progress.end();
  jsonl.close();
  if (!jsonl) throw Error(fmt::format("{}: writing frames.jsonl failed", folder.path().string()));
  for (auto& w : overlays) w.release();
  motion.motion.frame_count = done;
  write_bvh(folder.path() / "motion.bvh", motion);

  const double loop_s = std::chrono::duration<double>(Clock::now() - loop_start).count();
  nlohmann::json summary = {
      {"frames", done},
      {"corrupt_frames", corrupt_frames},
      {"views", V},
      {"cameras", camera_names(cameras)},
      {"frame_range", job.frames.to_string()},
      {"init", job.init.source},
      {"body", job.options.body.empty() ? nlohmann::json(nullptr) : nlohmann::json(job.options.body.string())},
      {"optimizer", job.options.optimizer},
      {"optimizer_options", job.options.optimizer_options},
      {"hypotheses_option", job.options.hypotheses},
      {"seed", job.options.seed},
      {"empty_frames", job.options.empty_frames},
      {"background", paths_json(job.options.background)},
      {"foreground_at", job.options.foreground_at_input ? "input" : "work"},
      {"foreground_threshold", job.options.foreground_threshold},
      {"root_pivot", job.options.root_pivot},
      {"search_from_truth", job.options.search_from_truth},
      {"backend", job.options.backend},
      {"device", tracker.device()},
      {"work_size", {tracker.observer(0).work_size().width, tracker.observer(0).work_size().height}},
      {"coarse_work_size", coarse_size_json(tracker)},
      {"hypotheses", hypotheses},
      {"frames_per_second", loop_s > 0 ? done / loop_s : 0.0},
      {"hypotheses_per_second", loop_s > 0 ? hypotheses / loop_s : 0.0},
      {"ms",
       {{"background_init", background_ms},
        {"observation", observe_ms},
        {"rendering", render_ms},
        {"host_search", search_ms},
        {"appearance", appearance_ms},
        {"output", output_ms},
        {"per_frame_mean", done > 0 ? loop_s * 1000.0 / done : 0.0},
        {"per_frame_max", frame_ms_max},
        {"total", std::chrono::duration<double, std::milli>(Clock::now() - start).count()}}},
      {"shape_fit", job.options.fit_shape ? tracker.shape_fit().to_json(tracker.body()) : nlohmann::json(nullptr)},
      {"peak_rss_mib", peak_rss_mib()},
      {"rss_after_first_frame_mib", rss_after_first},
      {"rss_at_end_mib", current_rss_mib()},
      {"lost_views", lost.to_json()},
      {"outputs", nlohmann::json::array({"motion.bvh", "frames.jsonl", "summary.json"})}};
  for (int v = 0; v < static_cast<int>(overlays.size()); ++v) summary["outputs"].push_back(fmt::format("overlay_cam{}.mp4", v + 1));
  write_file_atomic(folder.path() / "summary.json", [&](std::ostream& s) { s << summary.dump(2) << '\n'; });
  folder.commit();
  return summary;
}

}  // namespace hypotrack
