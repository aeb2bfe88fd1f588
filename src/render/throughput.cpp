#include "hypotrack/render/throughput.hpp"

#include <algorithm>
#include <chrono>
#include <fstream>
#include <string>
#include <vector>

#include "hypotrack/util/error.hpp"

namespace hypotrack {

double peak_resident_mb() {
  std::ifstream status("/proc/self/status");
  std::string line;
  while (std::getline(status, line)) {
    if (line.rfind("VmHWM:", 0) == 0) return std::stod(line.substr(6)) / 1024.0;  // kB
  }
  return 0.0;
}

void reset_peak_resident() {
  // Writing 5 to clear_refs resets VmHWM to the current RSS (Linux ≥ 4.0).
  std::ofstream("/proc/self/clear_refs") << "5";
}

Throughput measure_throughput(Renderer& renderer, const Workload& workload, const ThroughputOptions& options) {
  if (options.repeat < 1) throw Error("bench: --repeat must be at least 1");
  const int timed = options.timed_hypotheses > 0 ? std::min(options.timed_hypotheses, options.hypotheses)
                                                 : options.hypotheses;
  const BatchRequest request = workload.request(timed);
  BatchResult result;
  reset_peak_resident();
  renderer.render(request, result);  // warm-up: pipelines, buffers, scratch
  std::vector<std::pair<double, StageTimes>> runs;
  for (int r = 0; r < options.repeat; ++r) {
    const auto start = std::chrono::steady_clock::now();
    renderer.render(request, result);
    const std::chrono::duration<double> elapsed = std::chrono::steady_clock::now() - start;
    runs.emplace_back(elapsed.count(), result.stages);
  }
  std::sort(runs.begin(), runs.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  const auto& median = runs[runs.size() / 2];
  Throughput t;
  t.backend = result.backend;
  t.device = result.device;
  t.hypotheses = options.hypotheses;
  t.timed_hypotheses = timed;
  t.seconds = median.first;
  t.hyp_per_s = timed / median.first;
  t.stages = median.second;
  t.peak_mem_mb = peak_resident_mb();
  t.result = std::move(result);
  return t;
}

}  // namespace hypotrack
