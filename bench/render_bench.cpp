// Throughput of the CPU renderers on the issue-5 workload: real poses of the sample walk,
// perturbed by a few degrees per joint and centimetres at the root, the body filling 80% of the
// frame height, one view, 20 region groups, full reductions (histograms, silhouettes,
// Bhattacharyya against reference histograms). Counter hyp_per_s = hypotheses per second.
//   render_bench --benchmark_filter=embree/160x120
#include <benchmark/benchmark.h>

#include <fmt/format.h>

#include <algorithm>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <string>
#include <vector>

#include "hypotrack/io/bvh.hpp"
#include "hypotrack/model/body_model.hpp"
#include "hypotrack/observe/colour_bins.hpp"
#include "hypotrack/render/framing.hpp"
#include "hypotrack/render/renderer.hpp"

namespace hypotrack {
namespace {

constexpr int kBaseFrame = 650;  // mid-stride in the sample walk

// 20 groups: one per part, the torso, upper arms and upper legs split in halves along l.
RegionGroups twenty_groups(const BodyModel& body) {
  static const std::vector<std::string> split = {"torso", "left_upper_arm", "right_upper_arm", "left_upper_leg",
                                                 "right_upper_leg"};
  RegionGroups groups;
  groups.group_of.resize(static_cast<std::size_t>(body.atomic_region_count()));
  std::uint16_t next = 0;
  for (int p = 0; p < static_cast<int>(body.parts.size()); ++p) {
    const Part& part = body.parts[p];
    const bool halves = std::find(split.begin(), split.end(), part.name) != split.end();
    const std::uint16_t lower = next++, upper = halves ? next++ : lower;
    const int side = part.grid.l_divisions * part.grid.theta_divisions;
    for (int r = 0; r < region_count(part); ++r) {
      const bool top = r < side ? (r / part.grid.theta_divisions) * 2 >= part.grid.l_divisions : r == side + 1;
      groups.group_of[body.region_base(p) + r] = top ? upper : lower;
    }
  }
  groups.group_count = next;
  return groups;
}

struct Workload {
  BvhFile bvh = read_bvh(std::string(HYPOTRACK_DATA_DIR) + "/mocap/cmu_131_01_start_walk_stop.bvh");
  BodyModel body = build_body_model(bvh.skeleton);
  std::vector<double> poses;
  Camera camera;
  std::vector<std::uint16_t> bins;
  std::vector<std::uint8_t> foreground, edges;
  ViewObservation observation;
  RegionGroups groups = twenty_groups(body);
  std::vector<float> reference;
  int hypotheses;

  Workload(int width, int height, int batch) : hypotheses(batch) {
    const auto base = bvh.motion.frame(kBaseFrame);
    camera = front_camera(bvh.skeleton, body, base, width, height, 0.8);
    std::mt19937 rng(1);
    std::normal_distribution<double> degrees(0.0, 3.0), metres(0.0, 0.03);
    for (int h = 0; h < batch; ++h)
      for (const Joint& j : bvh.skeleton.joints)
        for (std::size_t c = 0; c < j.channels.size(); ++c)
          poses.push_back(base[j.first_channel + c] +
                          (is_rotation(j.channels[c]) ? degrees(rng) : metres(rng) / bvh.skeleton.units.scale));
    cv::Mat image = cv::imread(std::string(HYPOTRACK_DATA_DIR) + "/frames/pose2sim_cam01_f030.jpg");
    cv::resize(image, image, cv::Size(width, height), 0, 0, cv::INTER_AREA);
    bins = colour_bin_image(image);

    // The unperturbed pose gives the observation's foreground, edges and reference histograms.
    BatchRequest truth;
    truth.skeleton = &bvh.skeleton;
    truth.body = &body;
    truth.hypotheses = 1;
    truth.poses = base;
    truth.views = {&camera, 1};
    const std::vector<std::uint8_t> none(static_cast<std::size_t>(width) * height, 0);
    const ViewObservation plain{width, height, bins, none, {}};
    truth.observations = {&plain, 1};
    truth.groups = &groups;
    truth.outputs = {true, true, false};
    BatchResult result;
    RendererOptions options;
    options.backend = "embree";
    make_renderer(options)->render(truth, result);
    cv::Mat silhouette(height, width, CV_8U);
    foreground.resize(none.size());
    for (std::size_t p = 0; p < none.size(); ++p) {
      const bool model = result.labels[p] != kBackgroundLabel;
      foreground[p] = model ? 235 : 20;
      silhouette.data[p] = model ? 0 : 255;
    }
    cv::Mat distance;
    cv::distanceTransform(silhouette, distance, cv::DIST_L2, 3);
    edges.resize(none.size());
    for (std::size_t p = 0; p < none.size(); ++p)
      edges[p] = static_cast<std::uint8_t>(std::min(255.0f, distance.at<float>(static_cast<int>(p))));
    observation = {width, height, bins, foreground, edges};
    reference.resize(static_cast<std::size_t>(groups.group_count) * kColourBins);
    for (int g = 0; g < groups.group_count; ++g) {
      const std::uint32_t n = result.group_pixels[g];
      for (int b = 0; b < kColourBins; ++b)
        reference[g * kColourBins + b] =
            n > 0 ? static_cast<float>(result.histograms[g * kColourBins + b]) / n : 1.0f / kColourBins;
    }
  }

  BatchRequest request() const {
    BatchRequest r;
    r.skeleton = &bvh.skeleton;
    r.body = &body;
    r.hypotheses = hypotheses;
    r.poses = poses;
    r.views = {&camera, 1};
    r.observations = {&observation, 1};
    r.groups = &groups;
    r.reference = reference;
    return r;
  }
};

void run(benchmark::State& state, const std::string& backend, int width, int height, int batch, int threads) {
  const Workload workload(width, height, batch);
  RendererOptions options;
  options.backend = backend;
  options.threads = threads;
  const auto renderer = make_renderer(options);
  const BatchRequest request = workload.request();
  BatchResult result;
  renderer->render(request, result);  // warm-up: scratch allocated once
  std::uint64_t pixels = 0;
  for (const auto& s : result.silhouettes) pixels += s.model_pixels;
  StageTimes stages;
  for (auto _ : state) {
    renderer->render(request, result);
    benchmark::DoNotOptimize(result.bhattacharyya.data());
    stages.upload_ms += result.stages.upload_ms;
    stages.render_ms += result.stages.render_ms;
    stages.reduce_ms += result.stages.reduce_ms;
  }
  const double n = static_cast<double>(state.iterations());
  state.counters["hyp_per_s"] = benchmark::Counter(static_cast<double>(batch) * n, benchmark::Counter::kIsRate);
  state.counters["model_px"] = static_cast<double>(pixels) / batch;
  state.counters["prepare_ms"] = stages.upload_ms / n;
  state.counters["render_ms"] = stages.render_ms / n;
  state.counters["reduce_ms"] = stages.reduce_ms / n;
}

const bool registered = [] {
  struct Size {
    int w, h;
  };
  for (const Size s : {Size{160, 120}, Size{320, 240}, Size{640, 480}}) {
    for (int batch : {256, 1024, 4096}) {
      for (int threads : {0, 1}) {
        benchmark::RegisterBenchmark(
            fmt::format("embree/{}x{}/batch:{}/threads:{}", s.w, s.h, batch, threads == 0 ? "all" : "1").c_str(),
            [=](benchmark::State& st) { run(st, "embree", s.w, s.h, batch, threads); })
            ->Unit(benchmark::kMillisecond)
            ->UseRealTime();
      }
    }
    // The naive loop costs the same per hypothesis at any batch size; a small batch suffices.
    const int naive_batch = s.w <= 160 ? 32 : 4;
    benchmark::RegisterBenchmark(fmt::format("naive/{}x{}/batch:{}", s.w, s.h, naive_batch).c_str(),
                                 [=](benchmark::State& st) { run(st, "naive", s.w, s.h, naive_batch, 1); })
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
  }
  return true;
}();

}  // namespace
}  // namespace hypotrack

BENCHMARK_MAIN();
