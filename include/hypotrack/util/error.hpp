#pragma once
// One exception type for every user-facing failure. Its message is a complete one-line
// reason ("file:line: what is wrong"); the CLI prints it as is and exits non-zero.
#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>

namespace hypotrack {

class Error : public std::runtime_error {
public:
  using std::runtime_error::runtime_error;
};

// Throws Error("<file>:<line>: <message>"); line <= 0 leaves the line out.
[[noreturn]] void fail_at(const std::filesystem::path& file, int line, std::string_view message);

}  // namespace hypotrack
