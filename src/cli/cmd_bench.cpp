// hypotrack bench: hypotheses per second of every backend against the naive reference loop,
// measured side by side in one run (docs/performance.md).
#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <sys/utsname.h>
#include <thread>

#include "cli/command.hpp"
#include "cli/schema_options.hpp"
#include "cli/plot.hpp"
#include "hypotrack/batch/track_runner.hpp"
#include "hypotrack/io/bvh.hpp"
#include "hypotrack/model/body_model.hpp"
#include "hypotrack/render/throughput.hpp"
#include "hypotrack/render/verify.hpp"
#include "hypotrack/render/workload.hpp"
#include "hypotrack/observe/observer.hpp"
#include "hypotrack/track/options_schema.hpp"
#include "hypotrack/track/track_bench.hpp"
#include "hypotrack/util/atomic_file.hpp"
#include "hypotrack/util/error.hpp"
#include "hypotrack/util/text_file.hpp"
#include "hypotrack/util/limits.hpp"
#include "render/vulkan/vulkan_renderer.hpp"

namespace hypotrack::cli {
namespace {

constexpr int kMinNaiveHypotheses = 32;

// Every backend renders the same request (the naive loop a prefix of it): their scores must be
// identical, Bhattacharyya within the strict verify tolerance. Throws naming the first difference.
void cross_check(const std::string& name, const BatchResult& test, const std::string& ref_name, const BatchResult& ref,
                 const std::string& where) {
  const std::size_t items = std::min(test.silhouettes.size(), ref.silhouettes.size());
  const std::size_t G = static_cast<std::size_t>(ref.groups);
  for (std::size_t i = 0; i < items; ++i) {
    bool same = test.silhouettes[i] == ref.silhouettes[i];
    for (std::size_t g = 0; g < G && same; ++g)
      same = test.group_pixels[i * G + g] == ref.group_pixels[i * G + g] &&
             std::abs(static_cast<double>(test.bhattacharyya[i * G + g]) - ref.bhattacharyya[i * G + g]) <=
                 kStrictBcTolerance;
    if (!same)
      throw Error(fmt::format("bench: the {} and {} scores differ at {} (item {}: {} vs {} model pixels); "
                              "`hypotrack verify` compares them in detail",
                              name, ref_name, where, i, test.silhouettes[i].model_pixels, ref.silhouettes[i].model_pixels));
  }
}

struct BenchArgs {
  std::vector<int> widths, heights, batches{64, 256, 1024, 4096}, views{1, 4};
  std::vector<std::string> backends{"vulkan", "embree", "naive"};
  int repeat = 3;
  int naive_hypotheses = 32;
  int frame = 650;
  std::string bvh, plot, out, device, replot;
  bool json = false;
  // --track: the tracker's speed on a synthetic walk (track/track_bench.hpp).
  bool track = false;
  std::vector<int> track_views{4, 1};
  std::string track_size = "640x480";
  int track_frames = 6;
  std::shared_ptr<SchemaFlags> track_options;   // the tracker's options as --track-<key>
};

std::string read_first(const char* file, const std::string& key) {
  std::ifstream in(file);
  std::string line;
  while (std::getline(in, line))
    if (line.rfind(key, 0) == 0) {
      auto pos = line.find(':');
      auto value = line.substr(pos + 1);
      value.erase(0, value.find_first_not_of(" \t"));
      return value;
    }
  return "";
}

nlohmann::json machine_info() {
  utsname u{};
  uname(&u);
  return {{"cpu", read_first("/proc/cpuinfo", "model name")},
          {"cores", std::thread::hardware_concurrency()},
          {"memory", read_first("/proc/meminfo", "MemTotal")},
          {"kernel", std::string(u.sysname) + " " + u.release},
          {"hypotrack", HYPOTRACK_VERSION}};
}

// One panel per view count, one line per (backend, size), all read off the results themselves
// (so a saved report can be re-plotted with --replot).
void write_plot(const std::string& path, const nlohmann::json& results) {
  std::vector<int> views;
  std::vector<std::string> backends;
  std::vector<std::pair<int, int>> sizes;
  auto add = [](auto& list, const auto& value) {
    if (std::find(list.begin(), list.end(), value) == list.end()) list.push_back(value);
  };
  for (const auto& r : results) {
    add(views, r.at("views").get<int>());
    add(backends, r.at("backend").get<std::string>());
    add(sizes, std::pair{r.at("width").get<int>(), r.at("height").get<int>()});
  }
  std::vector<PlotPanel> panels;
  for (int v : views) {
    PlotPanel panel;
    panel.title = fmt::format("{} view{}", v, v > 1 ? "s" : "");
    for (std::size_t bi = 0; bi < backends.size(); ++bi)
      for (std::size_t si = 0; si < sizes.size(); ++si) {
        PlotSeries s;
        s.label = fmt::format("{} {}x{}", backends[bi], sizes[si].first, sizes[si].second);
        s.colour_index = static_cast<int>(bi);
        s.style_index = static_cast<int>(si);
        for (const auto& r : results)
          if (r["views"] == v && r["width"] == sizes[si].first && r["height"] == sizes[si].second &&
              r["backend"] == backends[bi])
            s.points.emplace_back(r["batch"].get<int>(), r["hyp_per_s"].get<double>());
        if (!s.points.empty()) panel.series.push_back(std::move(s));
      }
    panels.push_back(std::move(panel));
  }
  write_loglog_plot(path, panels, "batch size (hypotheses)", "hypotheses / s");
}

void replot(const BenchArgs& args) {
  if (args.plot.empty()) throw Error("bench: --replot needs --plot FILE.png");
  const std::filesystem::path inputs[] = {args.replot};
  check_not_an_input(args.plot, inputs);
  const std::string text = read_text_file(args.replot, text_kind::kTrackSummary);
  nlohmann::json report;
  try {
    report = nlohmann::json::parse(text);
    write_plot(args.plot, report.at("results"));
  } catch (const nlohmann::json::exception& e) {
    fail_at(args.replot, 0, std::string("not a bench report: ") + e.what());
  }
  emit(args.json, {{"plot", args.plot}, {"results", report["results"].size()}}, "bench: plot written to " + args.plot);
}

void run_track_bench(const BenchArgs& args) {
  TrackBenchOptions o;
  o.size = parse_work_size(args.track_size, "--track-size");
  o.frames = args.track_frames;
  const batch::RunOptions run = batch::run_options(args.track_options->given());
  o.tracker = run.options;
  o.keypoints = run.keypoints;
  o.keypoint_model = run.keypoint_model;
  for (int views : args.track_views) {   // every setting checked before the first (long) run
    o.views = views;
    o.validate();
  }
  nlohmann::json results = nlohmann::json::array();
  std::string table = fmt::format("{:>5} {:>9} {:>9} {:>9} {:>9} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8} {:>5}\n", "views", "size",
                                  "work", "frames/s", "hyp/s", "hyp/fr", "rend/fr", "kp ms", "obs ms", "rend ms", "search", "appear", "other", "MPJPE", "lost");
  for (int views : args.track_views) {
    o.views = views;
    std::cerr << fmt::format("bench: track {} view{} {} ...\n", views, views > 1 ? "s" : "", args.track_size);
    nlohmann::json r = bench_track(o);
    const auto& ms = r["ms_per_frame"];
    table += fmt::format("{:>5} {:>9} {:>9} {:>9.2f} {:>9.0f} {:>8.0f} {:>8.0f} {:>8.1f} {:>8.1f} {:>8.1f} {:>8.1f} {:>8.1f} {:>8.1f} {:>6.1f}mm {:>5}\n", views,
                         args.track_size, fmt::format("{}x{}", r["work_size"][0].get<int>(), r["work_size"][1].get<int>()),
                         r["frames_per_second"].get<double>(), r["hypotheses_per_second"].get<double>(),
                         r["hypotheses_per_frame"].get<double>(), r["rendered_per_frame"].get<double>(), ms["keypoints"].get<double>(), ms["observation"].get<double>(), ms["rendering"].get<double>(), ms["host_search"].get<double>(),
                         ms["appearance"].get<double>(), ms["other"].get<double>(), r["mpjpe_mm"].get<double>(), r["lost_frames"].get<int>());
    results.push_back(std::move(r));
  }
  table += fmt::format("peak RSS {:.0f} MiB", results.back()["peak_rss_mib"].get<double>());
  const nlohmann::json report = {{"machine", machine_info()}, {"track", results}};
  if (!args.out.empty()) write_file_atomic(args.out, [&](std::ostream& s) { s << report.dump(2) << '\n'; });
  emit(args.json, report, table);
}

void run_bench(const BenchArgs& args) {
  if (!args.replot.empty()) return replot(args);
  if (args.track) return run_track_bench(args);
  std::vector<std::pair<int, int>> sizes;
  if (args.widths.empty() != args.heights.empty()) throw Error("bench: give both --width and --height");
  if (args.widths.empty()) sizes = {{160, 120}, {320, 240}, {640, 480}};
  else {
    if (args.widths.size() != args.heights.size()) throw Error("bench: --width and --height need as many values");
    for (std::size_t i = 0; i < args.widths.size(); ++i) sizes.emplace_back(args.widths[i], args.heights[i]);
  }
  for (const auto& [w, h] : sizes)
    if (w < 1 || h < 1 || w > kMaxImageSide || h > kMaxImageSide)
      throw Error(fmt::format("bench: frame size {}x{} must be 1 to {} a side (docs/limits.md)", w, h, kMaxImageSide));
  for (int b : args.batches) {
    if (b < 1) throw Error("bench: batch sizes must be positive");
    check_limit("bench: --batch", b, kMaxHypotheses);
  }
  for (int v : args.views)
    if (v < 1 || v > kMaxViews) throw Error(fmt::format("bench: view counts must be 1..{}, got {}", kMaxViews, v));
  check_limit("bench: --naive-hypotheses", args.naive_hypotheses, kMaxHypotheses);
  check_limit("bench: --repeat", args.repeat, kMaxIterations);
  for (const auto& name : args.backends)
    if (name != "vulkan" && name != "embree" && name != "naive") throw Error("bench: unknown backend '" + name + "'");
  if (args.naive_hypotheses < kMinNaiveHypotheses)
    throw Error(fmt::format("bench: --naive-hypotheses must be at least {} (one timed run of a few is noise), got {}",
                            kMinNaiveHypotheses, args.naive_hypotheses));

  const auto motion_path = args.bvh.empty() ? default_motion_path() : std::filesystem::path(args.bvh);
  // Before the run: neither output may be the input (a check failing after it would leave the other written).
  const std::filesystem::path inputs[] = {motion_path};
  for (const std::string& output : {args.out, args.plot})
    if (!output.empty()) check_not_an_input(output, inputs);
  const BvhFile bvh = read_bvh(motion_path);
  const BodyModel body = build_body_model(bvh.skeleton);
  RendererOptions reference_options;
  reference_options.backend = "embree";
  auto reference = make_renderer(reference_options);
  std::map<std::string, std::unique_ptr<Renderer>> renderers;
  for (const auto& name : args.backends) {
    RendererOptions options;
    options.backend = name;
    options.device = args.device;
    renderers[name] = make_renderer(options);
    if (renderers[name]->backend() != name)
      throw Error(fmt::format("bench: the {} renderer is unavailable here (it fell back to {})", name,
                              renderers[name]->backend()));
  }
  const int max_batch = *std::max_element(args.batches.begin(), args.batches.end());
  bool frame_warned = false;
  int frame_used = args.frame;

  nlohmann::json results = nlohmann::json::array();
  std::string table = fmt::format("{:<8} {:<28} {:>9} {:>5} {:>6} {:>12} {:>9} {:>9} {:>9}\n", "backend", "device",
                                  "size", "views", "batch", "hyp/s", "render ms", "peak MiB", "x naive");
  for (auto [width, height] : sizes) {
    for (int views : args.views) {
      WorkloadOptions wopt;
      wopt.width = width;
      wopt.height = height;
      wopt.views = views;
      wopt.hypotheses = max_batch;
      wopt.frame = args.frame;
      Workload workload(bvh, body, wopt, *reference);
      if (workload.options().frame != args.frame && !frame_warned) {
        std::cerr << fmt::format("bench: --frame {} is past the end of {}; using its last frame, {}\n", args.frame,
                                 motion_path.string(), workload.options().frame);
        frame_warned = true;
      }
      frame_used = workload.options().frame;
      for (int batch : args.batches) {
        std::map<std::string, double> rate;
        std::map<std::string, BatchResult> scores;
        for (const auto& name : args.backends) {
          std::cerr << fmt::format("bench: {} {}x{} views {} batch {} ...\n", name, width, height, views, batch);
          ThroughputOptions topt;
          topt.hypotheses = batch;
          topt.repeat = args.repeat;
          // The naive loop's cost per hypothesis is flat by construction: time a prefix.
          topt.timed_hypotheses = name == "naive" ? args.naive_hypotheses : 0;
          Throughput t = measure_throughput(*renderers[name], workload, topt);
          const std::optional<VulkanKernelInfo> kernel = vulkan_kernel_info(*renderers[name]);
          rate[name] = t.hyp_per_s;
          scores[name] = std::move(t.result);
          nlohmann::json r = {{"backend", t.backend}, {"device", t.device}, {"width", width}, {"height", height},
                              {"views", views}, {"batch", batch}, {"timed_hypotheses", t.timed_hypotheses},
                              {"hyp_per_s", t.hyp_per_s}, {"seconds", t.seconds},
                              {"stage_ms", {{"upload", t.stages.upload_ms}, {"render", t.stages.render_ms},
                                            {"reduce", t.stages.reduce_ms}, {"download", t.stages.download_ms}}},
                              {"peak_mem_mb", t.peak_mem_mb}};
          if (kernel) {
            r["kernel"] = {{"workgroup_size", kernel->workgroup_size}, {"workgroup_limit", kernel->workgroup_limit},
                           {"shared_bytes", kernel->shared_bytes}, {"shared_limit", kernel->shared_limit},
                           {"reductions", kernel->host_reductions ? "host" : "kernel"},
                           {"statistics", nlohmann::json::object()}};
            for (const auto& [key, value] : kernel->statistics) r["kernel"]["statistics"][key] = value;
          }
          results.push_back(r);
        }
        // Against the first backend that rendered the whole batch (the naive loop renders a prefix).
        const auto full = std::find_if(args.backends.begin(), args.backends.end(), [](const auto& n) { return n != "naive"; });
        const std::string& ref_name = full != args.backends.end() ? *full : args.backends.front();
        for (const auto& name : args.backends)
          if (name != ref_name)
            cross_check(name, scores[name], ref_name, scores[ref_name],
                        fmt::format("{}x{}, {} views, batch {}", width, height, views, batch));
        for (std::size_t i = results.size() - args.backends.size(); i < results.size(); ++i) {
          results[i]["scores_match"] = ref_name;
          auto& r = results[i];
          if (rate.count("naive") && rate["naive"] > 0) r["speedup_vs_naive"] = r["hyp_per_s"].get<double>() / rate["naive"];
          table += fmt::format("{:<8} {:<28.28} {:>9} {:>5} {:>6} {:>12.0f} {:>9.2f} {:>9.0f} {:>9}\n",
                               r["backend"].get<std::string>(), r["device"].get<std::string>(),
                               fmt::format("{}x{}", width, height), views, batch, r["hyp_per_s"].get<double>(),
                               r["stage_ms"]["render"].get<double>(), r["peak_mem_mb"].get<double>(),
                               r.contains("speedup_vs_naive") ? fmt::format("{:.1f}", r["speedup_vs_naive"].get<double>())
                                                              : std::string("-"));
        }
      }
    }
  }
  const nlohmann::json report = {{"machine", machine_info()}, {"motion", motion_path.string()},
                                 {"frame", frame_used}, {"repeat", args.repeat}, {"results", results}};
  // The plot first: an image format the name does not give fails there, before the report is written.
  if (!args.plot.empty()) write_plot(args.plot, results);
  if (!args.out.empty()) write_file_atomic(args.out, [&](std::ostream& o) { o << report.dump(2) << '\n'; });
  emit(args.json, report, table);
}

const CommandRegistrar bench_registrar(60, [](CLI::App& app) {
  auto args = std::make_shared<BenchArgs>();
  auto* cmd = app.add_subcommand("bench", "Throughput of the backends against a naive reference loop");
  cmd->add_option("--width", args->widths, "Frame widths (default sweep: 160 320 640)");
  cmd->add_option("--height", args->heights, "Frame heights, one per width");
  cmd->add_option("--batch", args->batches, "Batch sizes")->capture_default_str();
  cmd->add_option("--views", args->views, "View counts")->capture_default_str();
  cmd->add_option("--backend", args->backends, "Backends: vulkan embree naive")->capture_default_str();
  cmd->add_option("--repeat", args->repeat, "Timed runs per figure (median reported)")->capture_default_str();
  cmd->add_option("--naive-hypotheses", args->naive_hypotheses, "Hypotheses the naive loop times per figure")
      ->capture_default_str();
  cmd->add_option("--bvh", args->bvh, "Motion file (default: the committed sample)");
  cmd->add_option("--frame", args->frame, "Base frame of the motion")->capture_default_str();
  cmd->add_option("--device", args->device, "Vulkan device name or index");
  cmd->add_option("--plot", args->plot, "Write hypotheses/s against batch size as PNG");
  cmd->add_option("--out", args->out, "Also write the JSON report to this file");
  cmd->add_option("--replot", args->replot, "Measure nothing: redraw --plot from a saved JSON report");
  cmd->add_flag("--track", args->track, "Measure tracking instead: a synthetic walk tracked in memory, time per stage");
  cmd->add_option("--track-views", args->track_views, "--track: view counts")->capture_default_str();
  cmd->add_option("--track-size", args->track_size, "--track: input size WxH")->capture_default_str();
  cmd->add_option("--track-frames", args->track_frames, "--track: frames, the first given, the rest searched and timed")
      ->capture_default_str();
  args->track_options = SchemaFlags::bench(*cmd);
  cmd->add_flag("--json", args->json, "Print one JSON object");
  cmd->callback([args] { run_bench(*args); });
});

}  // namespace
}  // namespace hypotrack::cli
