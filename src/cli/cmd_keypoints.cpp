// hypotrack keypoints: the 17 COCO keypoints of the person in every view and frame, by MoveNet
// (keypoints/detector.hpp), as OpenPose JSON files, a summary and optional overlay videos.
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <future>
#include <memory>
#include <numeric>
#include <opencv2/videoio.hpp>
#include <string>
#include <thread>
#include <vector>

#include "cli/command.hpp"
#include "hypotrack/io/frames.hpp"
#include "hypotrack/keypoints/detector.hpp"
#include "hypotrack/keypoints/keypoints.hpp"
#include "hypotrack/track/track_output.hpp"
#include "hypotrack/util/atomic_file.hpp"
#include "hypotrack/util/error.hpp"
#include "hypotrack/util/temp_folder.hpp"

namespace hypotrack::cli {
namespace {
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

// A run of frames shorter than this is not split off: its first frame's whole-image pass (and
// refinement) would cost about what running beside the others saves.
constexpr int kMinChainFrames = 4;

struct KeypointsCommandOptions {
  std::vector<std::string> videos;
  std::string calib, out, frames, model = "thunder";
  bool overlay = false, force = false, json = false;
};

double seconds_since(Clock::time_point start) { return std::chrono::duration<double>(Clock::now() - start).count(); }

// overlay_cam<K>.mp4 for every view, written as the frames come.
class Overlays {
public:
  Overlays(const fs::path& dir, const MultiViewReader& reader) {
    for (int v = 0; v < reader.views(); ++v) {
      const VideoInfo& info = reader.info(v);
      paths_.push_back(dir / fmt::format("overlay_cam{}.mp4", v + 1));
      // FFmpeg alone: OpenCV's fallbacks would read a '%' in the path as an image pattern.
      writers_.emplace_back(paths_.back().string(), cv::CAP_FFMPEG, cv::VideoWriter::fourcc('m', 'p', '4', 'v'),
                            info.fps > 0 ? info.fps : 25.0, cv::Size(info.width, info.height));
      if (!writers_.back().isOpened())
        throw Error(fmt::format("{}: cannot open the overlay video for writing", paths_.back().string()));
    }
  }
  void write(int view, cv::Mat frame, const KeypointSet& keypoints) {
    draw_keypoints(frame, keypoints);
    writers_[static_cast<std::size_t>(view)].write(frame);
  }
  // VideoWriter reports no write errors (a full disk): each overlay is read back.
  void finish(int frames) {
    for (auto& w : writers_) w.release();
    for (const fs::path& path : paths_) {
      try {
        if (probe_video(path).frame_count == frames) continue;
      } catch (const Error&) {
      }
      fail_at(path, 0, "write failed (the overlay video does not read back)");
    }
  }

private:
  std::vector<fs::path> paths_;
  std::vector<cv::VideoWriter> writers_;
};

const CommandRegistrar keypoints_registrar(72, [](CLI::App& app) {
  auto o = std::make_shared<KeypointsCommandOptions>();
  auto* cmd = app.add_subcommand("keypoints", "2D body keypoints (COCO-17) of the person in every view by MoveNet, as OpenPose JSON");
  cmd->add_option("--video", o->videos, "videos (or image folders), one per view")->required();
  cmd->add_option("--out", o->out, "output folder: cam<K>/NNNNNN_keypoints.json, summary.json (must be missing or empty)")
      ->required();
  cmd->add_option("--calib", o->calib, "calibration (OpenCV YAML, or Qualisys .qca.txt): each video's size is checked against its camera");
  cmd->add_option("--frames", o->frames, "frames A:B[:STEP], half-open (default: all)");
  cmd->add_option("--model", o->model, "MoveNet thunder (256x256, more accurate) or lightning (192x192, faster)")->capture_default_str();
  cmd->add_flag("--overlay", o->overlay, "also write overlay_cam<K>.mp4: the keypoints and limbs drawn on the frames");
  cmd->add_flag("--force", o->force, "replace an earlier keypoints output at --out");
  cmd->add_flag("--json", o->json, "print the summary as one JSON object");
  cmd->callback([o] {
    DetectorOptions options;
    options.model = parse_movenet_model(o->model);
    const FrameRange range = o->frames.empty() ? FrameRange{} : parse_frame_range(o->frames);
    const std::vector<fs::path> videos(o->videos.begin(), o->videos.end());
    nlohmann::json cameras = nullptr;
    if (!o->calib.empty()) cameras = camera_names(cameras_for_videos(o->calib, videos));
    int length = -1;
    for (const fs::path& video : videos) {
      const int count = probe_video(video).frame_count;
      length = length < 0 ? count : std::min(length, count);
    }
    const std::vector<int> indices = frame_indices(range, length, videos.front().string());
    const int total = static_cast<int>(indices.size());
    const int V = static_cast<int>(videos.size());
    // With fewer views than cores, each view's frames go as `chains` consecutive runs detected
    // side by side (one view's frames cannot: each crop comes from the frame before). Each run
    // starts as the clip does, from the whole image. The overlays are written in frame order,
    // so they keep one run.
    const int cores = std::clamp(static_cast<int>(std::thread::hardware_concurrency()), 1, kMaxDetectorProcesses);
    const int chains = o->overlay ? 1 : std::clamp(std::min(cores / V, total / kMinChainFrames), 1, cores);
    // The output is checked before Node starts: an existing folder is refused at once.
    OutputFolder folder(o->out, "keypoints", o->force);
    const auto start = Clock::now();
    options.views = V * chains;
    KeypointDetector detector(options);
    const double startup_s = seconds_since(start);
    for (int v = 1; v <= V; ++v) create_output_folder(openpose_json_path(folder.path(), v, 0).parent_path());
    // Chain c: the frames [c·total/chains, (c+1)·total/chains) of the range, views c·V … c·V + V − 1 of the follower.
    struct Chain {
      std::unique_ptr<MultiViewReader> reader;
      std::vector<cv::Mat> frames, next;
      int index = 0, next_index = 0;
      bool more = false, next_more = false;
    };
    std::vector<Chain> runs(static_cast<std::size_t>(chains));
    for (int c = 0; c < chains; ++c) {
      const int first = indices[static_cast<std::size_t>(c * total / chains)];
      const int last = indices[static_cast<std::size_t>((c + 1) * total / chains - 1)];
      Chain& run = runs[static_cast<std::size_t>(c)];
      run.reader = std::make_unique<MultiViewReader>(videos, FrameRange{first, last + 1, range.step});
      run.more = run.reader->read(run.frames, run.index);
    }
    KeypointFollower follower(detector, std::vector<std::optional<CropSquare>>(static_cast<std::size_t>(V * chains)));
    std::optional<Overlays> overlays;
    if (o->overlay) overlays.emplace(folder.path(), *runs.front().reader);
    ProgressBar bar(!o->json, total, "keypoints");
    std::vector<double> confidence(kCocoKeypointCount, 0.0);
    std::vector<cv::Mat> batch(static_cast<std::size_t>(V * chains));
    int done = 0;
    const auto loop_start = Clock::now();
    const auto any_more = [&] { return std::any_of(runs.begin(), runs.end(), [](const Chain& r) { return r.more; }); };
    while (any_more()) {
      TempFolder::throw_if_interrupted();
      // The next frames decode on another core while Node runs.
      std::future<void> ahead = std::async(std::launch::async, [&] {
        for (Chain& r : runs)
          if (r.more) r.next_more = r.reader->read(r.next, r.next_index);
      });
      for (int c = 0; c < chains; ++c)
        for (int v = 0; v < V; ++v) {
          const Chain& r = runs[static_cast<std::size_t>(c)];
          batch[static_cast<std::size_t>(c * V + v)] = r.more ? r.frames[static_cast<std::size_t>(v)] : cv::Mat();
        }
      const std::vector<KeypointSet> found = follower.next(batch);
      for (int c = 0; c < chains; ++c) {
        const Chain& r = runs[static_cast<std::size_t>(c)];
        if (!r.more) continue;
        for (int v = 0; v < V; ++v) {
          const KeypointSet& k = found[static_cast<std::size_t>(c * V + v)];
          for (int i = 0; i < kCocoKeypointCount; ++i) confidence[static_cast<std::size_t>(i)] += k[static_cast<std::size_t>(i)].confidence;
          write_openpose_json(openpose_json_path(folder.path(), v + 1, r.index), std::span<const KeypointSet>(&k, 1));
          if (overlays) overlays->write(v, r.frames[static_cast<std::size_t>(v)], k);
        }
        ++done;
      }
      bar.update(done, runs.front().index, seconds_since(loop_start), -1);
      ahead.get();
      for (Chain& r : runs) {
        if (!r.more) continue;
        std::swap(r.frames, r.next);
        r.index = r.next_index;
        r.more = r.next_more;
      }
    }
    const double loop_s = seconds_since(loop_start);
    bar.end();
    if (done == 0) throw Error(fmt::format("{}: no frames in the range {}", videos.front().string(), range.to_string()));
    if (overlays) overlays->finish(done);

    const int view_frames = done * V;
    nlohmann::json mean_confidence = nlohmann::json::object();
    for (int i = 0; i < kCocoKeypointCount; ++i)
      mean_confidence[std::string(coco_keypoint_names()[static_cast<std::size_t>(i)])] = confidence[static_cast<std::size_t>(i)] / view_frames;
    const double overall = std::accumulate(confidence.begin(), confidence.end(), 0.0) / (view_frames * kCocoKeypointCount);
    nlohmann::json summary = {
        {"model", movenet_model_name(options.model)},
        {"input_size", movenet_input_size(options.model)},
        {"backend", "tfjs-wasm"},
        {"videos", o->videos},
        {"cameras", cameras},
        {"range", range.to_string()},
        {"views", V},
        {"frames", done},
        {"view_frames", view_frames},
        {"inferences", detector.inferences()},
        {"processes", detector.processes()},
        {"chains", chains},
        {"startup_s", startup_s},
        {"ms_per_view_frame", 1000.0 * loop_s / view_frames},
        {"view_frames_per_second", view_frames / loop_s},
        {"inference_ms_per_view_frame", detector.inference_ms() / view_frames},
        {"mean_confidence", mean_confidence},
        {"mean_confidence_all", overall}};
    write_file_atomic(folder.path() / "summary.json", [&](std::ostream& s) { s << summary.dump(2) << "\n"; });
    folder.commit();
    emit(o->json, summary,
         fmt::format("keypoints: {} frames x {} views by MoveNet {} (tfjs-wasm): {:.2f} view-frames/s ({:.1f} ms each, "
                     "{} inferences), mean confidence {:.2f}; wrote {}",
                     done, V, movenet_model_name(options.model), view_frames / loop_s, 1000.0 * loop_s / view_frames,
                     detector.inferences(), overall, o->out));
  });
});

}  // namespace
}  // namespace hypotrack::cli
