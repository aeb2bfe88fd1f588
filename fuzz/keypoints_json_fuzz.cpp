// OpenPose keypoint JSON (keypoints/openpose_import.hpp): the parse, the layout detection and
// the mapping onto COCO-17.
#include "fuzz_target.hpp"
#include "hypotrack/keypoints/openpose_import.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return hypotrack::fuzz::accept_or_error(
      data, size, [](std::string_view text) { hypotrack::parse_openpose_json(text, "fuzz.json"); });
}
