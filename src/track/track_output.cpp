#include "hypotrack/track/track_output.hpp"

#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <charconv>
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
#include "hypotrack/util/limits.hpp"
#include "hypotrack/util/temp_folder.hpp"
#include "hypotrack/util/text_file.hpp"

namespace hypotrack {
namespace {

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

}  // namespace

double peak_rss_mib() {
  rusage usage{};
  ::getrusage(RUSAGE_SELF, &usage);
  return static_cast<double>(usage.ru_maxrss) / 1024.0;   // Linux: KiB
}

double current_rss_mib() {
  std::ifstream statm("/proc/self/statm");   // pages
  long pages = 0, resident = 0;
  statm >> pages >> resident;
  return static_cast<double>(resident) * static_cast<double>(::sysconf(_SC_PAGESIZE)) / (1024.0 * 1024.0);
}

ProgressBar::ProgressBar(bool on, int total, std::string label)
    : on_(on), total_(total), tty_(::isatty(STDERR_FILENO) != 0), label_(std::move(label)) {}

void ProgressBar::update(int done, int frame, double seconds, long long hypotheses) {
  if (!on_) return;
  const double fps = seconds > 0 ? done / seconds : 0.0;
  const double hps = seconds > 0 ? static_cast<double>(hypotheses) / seconds : 0.0;
  const int width = 24;
  const int filled = total_ > 0 ? std::min(width, done * width / total_) : 0;
  const std::string bar = std::string(static_cast<std::size_t>(filled), '#') + std::string(static_cast<std::size_t>(width - filled), '.');
  const std::string eta = total_ > 0 && fps > 0 ? clock_text((total_ - done) / fps) : "--:--";
  const std::string rate = hypotheses >= 0 ? fmt::format(" {:.0f} hyp/s", hps) : "";
  std::cerr << fmt::format("{}{} [{}] {}/{} frame {} {:.2f} frames/s{} ETA {}", tty_ ? "\r" : "", label_, bar, done,
                           total_ > 0 ? std::to_string(total_) : "?", frame, fps, rate, eta)
            << (tty_ ? "" : "\n") << std::flush;
}

void ProgressBar::end() {
  if (on_ && tty_) std::cerr << "\n";
}

nlohmann::json camera_names(const std::vector<Camera>& cameras) {
  nlohmann::json names = nlohmann::json::array();
  for (const Camera& c : cameras) names.push_back(c.name);
  return names;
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
  std::vector<Camera> cameras = select_cameras(read_cameras(calib), selection, calib);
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
  if (path_exists(entry) || colon == std::string::npos) return {entry, FrameRange{}};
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

// The frames of one view the background learns from are held at once, 3 bytes a pixel: refused
// before they are read when they cannot fit (a long high-resolution clip's empty frames).
void check_background_memory(const VideoReader& reader, std::size_t frames, std::string_view what) {
  const VideoInfo& info = reader.info();
  check_memory(fmt::format("track: {} ({} frames of {}x{})", what, frames, info.width, info.height),
               static_cast<double>(frames) * info.width * info.height * 3.0);
}

}  // namespace

void learn_background(Tracker& tracker, const std::vector<std::filesystem::path>& videos, const TrackerOptions& options,
                      int frame_count, const PersonMasks& person) {
  learn_background([&](int view, std::span<const cv::Mat> frames, BackgroundInit mode, std::span<const cv::Mat> masks) {
    tracker.initialise_background(view, frames, mode, masks);
  }, videos, options, frame_count, person);
}

void learn_background(const BackgroundSink& sink, const std::vector<std::filesystem::path>& videos, const TrackerOptions& options,
                      int frame_count, const PersonMasks& person) {
  // One view at a time: the frames are held at the input size (25 of 1080 × 1920 are 155 MB).
  if (!options.background.empty()) {
    // The empty scene, per view: the mean of up to background_frames of its frames, evenly spread.
    if (options.background.size() != videos.size())
      throw Error(fmt::format("background: {} empty-scene source{} for {} views (one per video, in their order)",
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
        check_background_memory(reader, wanted.size(), "the empty scene's background-frames");
        const std::vector<cv::Mat> picked = read_frames(reader, wanted);
        if (picked.empty()) throw Error("no frames to learn the background from");
        sink(static_cast<int>(v), picked, BackgroundInit::Mean, {});
      } catch (const Error& e) {
        throw Error(fmt::format("background: {}: {}", entry, e.what()));
      }
    }
    return;
  }
  const int empty = options.empty_frames;
  if (empty >= frame_count)
    throw Error(fmt::format("empty-frames: {}, but the videos have only {} frames", empty, frame_count));
  // The leading empty frames, or every `every`-th frame of the clip for the median.
  const bool masked = empty == 0 && person;
  const int count = masked ? std::min(options.background_frames, k_masked_background_frames) : options.background_frames;
  const int every = empty > 0 ? 1 : std::max(1, frame_count / count);
  std::vector<int> wanted;
  for (int k = 0; k < (empty > 0 ? empty : frame_count); k += every) wanted.push_back(k);
  for (std::size_t v = 0; v < videos.size(); ++v) {
    VideoReader reader(videos[v]);
    check_background_memory(reader, wanted.size(), empty > 0 ? "the empty-frames" : "the background-frames");
    const std::vector<cv::Mat> picked = read_frames(reader, wanted);
    if (picked.empty()) throw Error(fmt::format("{}: no frames to learn the background from", videos[v].string()));
    const std::vector<cv::Mat> masks = masked ? person(static_cast<int>(v), picked) : std::vector<cv::Mat>{};
    sink(static_cast<int>(v), picked, empty > 0 ? BackgroundInit::Mean : BackgroundInit::Median, masks);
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
  return fmt::format("at the first pose little of the model is foreground ({}; below {}): {}",
                     weak, kWeakForeground, k_median_start_reason);
}

}  // namespace hypotrack
