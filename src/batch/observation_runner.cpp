#include "hypotrack/batch/observation_runner.hpp"

#include <algorithm>
#include <fmt/format.h>
#include <fstream>
#include <memory>

#include "hypotrack/batch/checkpoint.hpp"
#include "hypotrack/batch/sha256.hpp"
#include "hypotrack/io/bvh.hpp"
#include "hypotrack/io/calibration.hpp"
#include "hypotrack/io/frames.hpp"
#include "hypotrack/observe/colour_bins.hpp"
#include "hypotrack/util/atomic_file.hpp"
#include "hypotrack/util/error.hpp"

namespace hypotrack::batch {
namespace fs = std::filesystem;
namespace {

constexpr int k_bins = 12 * 12 * 8;

void check_init(const SequenceSpec& spec) {
  if (spec.init_frame >= 0) {
    const auto bvh = read_bvh(spec.init_file);
    if (spec.init_frame >= bvh.motion.frame_count)
      fail_at(spec.init_file, 0, fmt::format("init frame {} is outside frames 0..{}", spec.init_frame, bvh.motion.frame_count - 1));
  } else {
    std::ifstream in(spec.init_file);
    try {
      if (!nlohmann::json::parse(in).is_object()) fail_at(spec.init_file, 0, "init pose: expected a JSON object");
    } catch (const nlohmann::json::exception& e) {
      fail_at(spec.init_file, 0, std::string("init pose is not JSON: ") + e.what());
    }
  }
  if (spec.skeleton) (void)read_bvh(*spec.skeleton);
}

struct View {
  std::unique_ptr<VideoReader> reader;
  std::unique_ptr<Undistorter> undistort;
  fs::path path;
};

}  // namespace

SequenceOutcome run_observation(const SequenceSpec& spec, const std::optional<Checkpoint>& resume, CheckpointSink& sink) {
  check_init(spec);
  auto cameras = read_calibration(spec.calib);
  if (cameras.size() < spec.videos.size())
    fail_at(spec.calib, 0, fmt::format("{} cameras for {} videos", cameras.size(), spec.videos.size()));
  std::vector<View> views;
  int shortest = -1;
  for (std::size_t v = 0; v < spec.videos.size(); ++v) {
    View view{std::make_unique<VideoReader>(spec.videos[v]), nullptr, spec.videos[v]};
    const auto& info = view.reader->info();
    fit_to_video(cameras[v], info.width, info.height, spec.videos[v].string());
    view.undistort = std::make_unique<Undistorter>(cameras[v]);
    shortest = shortest < 0 ? info.frame_count : std::min(shortest, info.frame_count);
    views.push_back(std::move(view));
  }
  const auto& range = spec.frames;
  const int end_hint = range.end >= 0 ? range.end : shortest;   // the container's count: for progress only
  const int total = std::max(0, (end_hint - range.begin + range.step - 1) / range.step);

  std::vector<std::vector<long long>> histograms(views.size(), std::vector<long long>(k_bins, 0));
  int frames = 0;
  int frame = range.begin;
  if (resume) {
    frame = resume->next_frame;
    frames = resume->state.at("frames").get<int>();
    histograms = resume->state.at("histograms").get<std::vector<std::vector<long long>>>();
  }
  std::ofstream out(spec.out_dir / "observations.jsonl", std::ios::binary | std::ios::app);
  if (!out) fail_at(spec.out_dir / "observations.jsonl", 0, "cannot open for writing");

  cv::Mat bgr;
  std::vector<std::uint16_t> bins;
  // Decoding is sequential: frames before `frame` are read and dropped.
  const auto read_view = [&](View& view, int index) {
    while (view.reader->next_index() <= index) {
      if (!view.reader->read(bgr)) return false;
    }
    return true;
  };
  for (; range.end < 0 || frame < range.end; frame += range.step) {
    nlohmann::json line = {{"frame", frame}, {"views", nlohmann::json::array()}};
    bool ended = false;
    for (std::size_t v = 0; v < views.size() && !ended; ++v) {
      if (!read_view(views[v], frame)) {
        if (range.end >= 0)
          fail_at(views[v].path, 0, fmt::format("the video ends before frame {} (frames {})", frame, to_string(range)));
        ended = true;
        break;
      }
      colour_bin_image(views[v].undistort->apply(bgr), bins);
      std::vector<int> counts(k_bins, 0);
      for (const auto b : bins) ++counts[b];
      for (int b = 0; b < k_bins; ++b) histograms[v][static_cast<std::size_t>(b)] += counts[static_cast<std::size_t>(b)];
      const auto mode = std::max_element(counts.begin(), counts.end()) - counts.begin();
      line["views"].push_back({{"occupied_bins", std::count_if(counts.begin(), counts.end(), [](int c) { return c > 0; })},
                               {"mode_bin", mode},
                               {"bins_sha256", sha256_hex({reinterpret_cast<const char*>(bins.data()), bins.size() * 2})}});
    }
    if (ended) break;
    out << line.dump() << '\n';
    ++frames;
    sink.frame_done(frames - 1, total);
    fault_point("frame");
    if (frames % sink.every() == 0) {
      out.flush();
      if (!out) fail_at(spec.out_dir / "observations.jsonl", 0, "write failed");
      sink.save({frame + range.step, {{"frames", frames}, {"histograms", histograms}}});
    }
  }
  out.close();
  if (!out) fail_at(spec.out_dir / "observations.jsonl", 0, "write failed");
  if (frames == 0) throw Error(fmt::format("{}: no frames in {}", spec.videos.front().string(), to_string(range)));
  write_file_atomic(spec.out_dir / "colour_histograms.json",
                    [&](std::ostream& o) { o << nlohmann::json{{"frames", frames}, {"histograms", histograms}}.dump() << '\n'; });
  return {frames, {}};
}

}  // namespace hypotrack::batch
