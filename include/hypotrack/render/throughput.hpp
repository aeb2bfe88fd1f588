#pragma once
// Throughput measurement of one renderer on one workload: hypotheses per second, time per
// stage and peak memory, as `hypotrack bench` and bench/ report them.
#include <string>

#include "hypotrack/render/renderer.hpp"
#include "hypotrack/render/workload.hpp"

namespace hypotrack {

struct ThroughputOptions {
  int hypotheses = 1024;  // batch size
  int repeat = 3;         // timed runs after one warm-up; the median is reported
  int timed_hypotheses = 0;  // time only this prefix of the batch (the naive loop); 0 = all
};

struct Throughput {
  std::string backend, device;
  int hypotheses = 0;          // batch size asked for
  int timed_hypotheses = 0;    // hypotheses actually rendered per timed run
  double seconds = 0;          // median wall time of one timed run
  double hyp_per_s = 0;
  StageTimes stages;           // of the median run
  double peak_mem_mb = 0;      // peak resident memory of the process during the measurement
  BatchResult result;          // of the last run, for cross-checking backends
};

Throughput measure_throughput(Renderer& renderer, const Workload& workload, const ThroughputOptions& options);

// Peak resident set size of this process in MiB since the last reset (Linux VmHWM).
double peak_resident_mb();
void reset_peak_resident();

}  // namespace hypotrack
