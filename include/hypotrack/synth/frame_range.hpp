#pragma once
// `--frames A:B[:STEP]`, half-open as a Python slice: A, A+STEP, ... below B. A empty is 0,
// B empty is the end of the sequence.
#include <optional>
#include <string_view>
#include <vector>

namespace hypotrack {

struct FrameRange {
  int start = 0;
  std::optional<int> stop;   // exclusive; none: to the end
  int step = 1;
};

// Throws Error("--frames '...': <reason>") for anything but non-negative A:B[:STEP], STEP ≥ 1.
FrameRange parse_frame_range(std::string_view text);

// The frame indices of `range` in a sequence of `count` frames; throws Error naming `where` when
// the range selects nothing or runs past the end.
std::vector<int> frame_indices(const FrameRange& range, int count, std::string_view where);

}  // namespace hypotrack
