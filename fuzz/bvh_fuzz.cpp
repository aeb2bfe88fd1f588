// BVH motion files (io/bvh.hpp): hierarchy, motion and unit detection.
#include "fuzz_target.hpp"
#include "hypotrack/io/bvh.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return hypotrack::fuzz::accept_or_error(data, size, [](std::string_view text) {
    const auto bvh = hypotrack::parse_bvh(text, "fuzz.bvh");
    // What a parsed file promises its users: a frame per row, every row whole.
    if (bvh.motion.values.size() != static_cast<std::size_t>(bvh.motion.frame_count) *
                                        static_cast<std::size_t>(bvh.motion.channel_count))
      __builtin_trap();
  });
}
