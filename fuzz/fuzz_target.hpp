#pragma once
// Shared by every fuzz target: the input as text, and the rule the targets check. A parser may
// reject any input, but only with hypotrack::Error (the CLI's one-line reason); any other
// exception escapes and libFuzzer (or the replay ctest) reports it, as it does crashes, leaks
// and sanitizer findings.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "hypotrack/util/error.hpp"

namespace hypotrack::fuzz {

template <class Parse>
int accept_or_error(const std::uint8_t* data, std::size_t size, Parse parse) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    parse(text);
  } catch (const Error&) {
  }
  return 0;
}

}  // namespace hypotrack::fuzz
