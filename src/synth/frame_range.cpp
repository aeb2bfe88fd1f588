#include "hypotrack/synth/frame_range.hpp"

#include <fmt/format.h>

#include "hypotrack/util/error.hpp"

namespace hypotrack {

std::vector<int> frame_indices(const FrameRange& range, int count, std::string_view where) {
  const int stop = range.stop < 0 ? count : range.stop;
  if (stop > count)
    throw Error(fmt::format("{}: --frames runs to {} but there are only {} frames", where, stop, count));
  std::vector<int> out;
  for (int k = range.start; k < stop; k += range.step) out.push_back(k);
  if (out.empty()) throw Error(fmt::format("{}: --frames selects no frame of {}", where, count));
  return out;
}

}  // namespace hypotrack
