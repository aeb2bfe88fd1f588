// The likelihood configuration YAML (likelihood/config.hpp): every key, range and the appearance
// options, read with yaml-cpp.
#include "fuzz_target.hpp"
#include "hypotrack/likelihood/config.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return hypotrack::fuzz::accept_or_error(
      data, size, [](std::string_view text) { hypotrack::parse_likelihood_config(text, "fuzz.yaml"); });
}
