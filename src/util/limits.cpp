#include "hypotrack/util/limits.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <thread>

#include "hypotrack/util/error.hpp"

namespace hypotrack {

void check_limit(std::string_view what, long long value, long long limit) {
  if (value > limit) throw Error(fmt::format("{} {}: more than the limit of {} (docs/limits.md)", what, value, limit));
}

int max_threads() { return kMaxThreadsPerCore * static_cast<int>(std::max(1u, std::thread::hardware_concurrency())); }

void check_threads(std::string_view option, long long threads) {
  if (threads > max_threads())
    throw Error(fmt::format("{} {}: more than the limit of {} ({} cores, {} threads a core; docs/limits.md)", option,
                            threads, max_threads(), max_threads() / kMaxThreadsPerCore, kMaxThreadsPerCore));
}

std::size_t physical_memory_bytes() {
  return static_cast<std::size_t>(::sysconf(_SC_PHYS_PAGES)) * static_cast<std::size_t>(::sysconf(_SC_PAGESIZE));
}

void check_memory(std::string_view what, double bytes) {
  const double total = static_cast<double>(physical_memory_bytes());
  if (bytes > total)
    throw Error(fmt::format("{} needs about {:.0f} MiB, more than the {:.0f} MiB of memory of this machine", what,
                            bytes / (1 << 20), total / (1 << 20)));
}

}  // namespace hypotrack
