// OpenCV FileStorage YAML calibrations (io/calibration.hpp), every camera validated.
#include "fuzz_target.hpp"
#include "hypotrack/io/calibration.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return hypotrack::fuzz::accept_or_error(
      data, size, [](std::string_view text) { hypotrack::parse_calibration(text, "fuzz.yaml"); });
}
