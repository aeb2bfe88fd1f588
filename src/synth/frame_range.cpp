#include "hypotrack/synth/frame_range.hpp"

#include <fmt/format.h>

#include <charconv>
#include <string>

#include "hypotrack/util/error.hpp"

namespace hypotrack {

FrameRange parse_frame_range(std::string_view text) {
  const auto bad = [&](std::string_view why) { return Error(fmt::format("--frames '{}': {}", text, why)); };
  std::vector<std::string_view> fields;
  std::size_t pos = 0;
  for (;;) {
    const std::size_t colon = text.find(':', pos);
    fields.push_back(text.substr(pos, colon == std::string_view::npos ? std::string_view::npos : colon - pos));
    if (colon == std::string_view::npos) break;
    pos = colon + 1;
  }
  if (fields.size() < 2 || fields.size() > 3) throw bad("expected A:B or A:B:STEP");
  const auto number = [&](std::string_view s) {
    int v = 0;
    const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
    if (r.ec != std::errc{} || r.ptr != s.data() + s.size() || v < 0) throw bad(fmt::format("'{}' is not a non-negative integer", s));
    return v;
  };
  FrameRange range;
  if (!fields[0].empty()) range.start = number(fields[0]);
  if (!fields[1].empty()) range.stop = number(fields[1]);
  if (fields.size() == 3 && !fields[2].empty()) range.step = number(fields[2]);
  if (range.step < 1) throw bad("STEP must be at least 1");
  if (range.stop && *range.stop <= range.start) throw bad("B must be greater than A");
  return range;
}

std::vector<int> frame_indices(const FrameRange& range, int count, std::string_view where) {
  const int stop = range.stop.value_or(count);
  if (stop > count)
    throw Error(fmt::format("{}: --frames runs to {} but there are only {} frames", where, stop, count));
  std::vector<int> out;
  for (int k = range.start; k < stop; k += range.step) out.push_back(k);
  if (out.empty()) throw Error(fmt::format("{}: --frames selects no frame of {}", where, count));
  return out;
}

}  // namespace hypotrack
