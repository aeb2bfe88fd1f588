// TRC marker files (io/trc.hpp: eval --truth/--estimate FILE.trc): the header, the marker names
// and the rows.
#include "fuzz_target.hpp"
#include "hypotrack/io/trc.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return hypotrack::fuzz::accept_or_error(data, size, [](std::string_view text) { hypotrack::parse_trc(text, "fuzz.trc"); });
}
