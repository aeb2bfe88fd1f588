#pragma once
// `--frames A:B[:STEP]`, half-open as a Python slice: A, A+STEP, ... below B. The range and its
// parser are io/frames.hpp's (FrameRange, parse_frame_range); here, the indices it selects.
#include <string_view>
#include <vector>

#include "hypotrack/io/frames.hpp"

namespace hypotrack {

// The frame indices of `range` in a sequence of `count` frames; throws Error naming `where` when
// the range selects nothing or runs past the end.
std::vector<int> frame_indices(const FrameRange& range, int count, std::string_view where);

}  // namespace hypotrack
