// Qualisys .qca calibrations (io/calibration.hpp): the XML reader and the conversion.
#include "fuzz_target.hpp"
#include "hypotrack/io/calibration.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return hypotrack::fuzz::accept_or_error(
      data, size, [](std::string_view text) { hypotrack::parse_qualisys(text, "fuzz.qca.txt"); });
}
