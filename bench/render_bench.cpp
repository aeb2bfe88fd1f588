// Throughput of the CPU renderers on the benchmark workload of `hypotrack bench`
// (include/hypotrack/render/workload.hpp: real poses of the sample walk, perturbed by a few
// degrees per joint and centimetres at the root, the body filling 80% of the frame height, one
// view, 20 region groups, full reductions). Counter hyp_per_s = hypotheses per second; the
// threads:1 variants show how the Embree backend scales over cores.
//   render_bench --benchmark_filter=embree/160x120
#include <benchmark/benchmark.h>

#include <fmt/format.h>

#include <string>

#include "hypotrack/io/bvh.hpp"
#include "hypotrack/model/body_model.hpp"
#include "hypotrack/render/renderer.hpp"
#include "hypotrack/render/workload.hpp"

namespace hypotrack {
namespace {

void run(benchmark::State& state, const std::string& backend, int width, int height, int batch, int threads) {
  static const BvhFile bvh = read_bvh(default_motion_path());
  static const BodyModel body = build_body_model(bvh.skeleton);
  RendererOptions options;
  options.backend = backend;
  options.threads = threads;
  const auto renderer = make_renderer(options);
  WorkloadOptions wopt;
  wopt.width = width;
  wopt.height = height;
  wopt.hypotheses = batch;
  const Workload workload(bvh, body, wopt, *renderer);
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
