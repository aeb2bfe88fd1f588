#pragma once
// The largest sizes and counts any command accepts, one constant per limit (docs/limits.md).
// Beyond them a run cannot fit in memory or would run far longer than any real use needs, so
// they are refused up front with the limit in the message rather than failing part-way.
#include <cstddef>
#include <string_view>

namespace hypotrack {

inline constexpr int kMaxImageSide = 16384;        // pixels a side of any image, view or working size
inline constexpr int kMaxViews = 64;              // cameras of one run
inline constexpr int kMaxHypotheses = 100000;      // hypotheses (particles) of one batch
inline constexpr int kMaxIterations = 10000;       // generations, layers, passes, samples of one search
inline constexpr int kMaxFrames = 1000000;         // frames of a clip: empty frames, ranges (9 h at 30 fps)
inline constexpr int kMaxMarkers = 1000;           // markers of a TRC file (a dense motion-capture set has a few hundred)
inline constexpr int kMaxKernelPixels = 255;       // a morphological opening's side
inline constexpr int kMaxThreadsPerCore = 4;       // thread counts: this many per core at most
inline constexpr int kMaxCpusPerTask = 4096;       // batch slurm --cpus: beyond any cluster node

// Throws Error("<what> <value>: more than the limit of <limit> (docs/limits.md)") when value > limit.
void check_limit(std::string_view what, long long value, long long limit);

// kMaxThreadsPerCore × the cores; an Error naming `option` when `threads` exceeds it.
int max_threads();
void check_threads(std::string_view option, long long threads);

// Throws Error when `bytes` (a run's estimate of its largest allocation, all buffers together)
// exceed the machine's physical memory: "<what> needs about N MiB, more than the M MiB of memory".
void check_memory(std::string_view what, double bytes);
std::size_t physical_memory_bytes();

}  // namespace hypotrack
