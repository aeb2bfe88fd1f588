#pragma once
// One exception type for every user-facing failure. Its message is a complete one-line
// reason ("file:line: what is wrong"); the CLI prints it as is and exits non-zero.
#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>

namespace hypotrack {

// `message` made safe to print on one line: control bytes (a NUL, a newline, an escape
// sequence) and bytes that are not UTF-8 become \xHH, and past kMaxMessageBytes the middle is
// left out, so text quoted from a hostile file can neither end the message early, break the
// line, drive the terminal nor fill the screen.
constexpr std::size_t kMaxMessageBytes = 1024;
std::string printable(std::string_view message);

class Error : public std::runtime_error {
public:
  explicit Error(std::string_view message) : std::runtime_error(printable(message)) {}
};

// Throws Error("<file>:<line>: <message>"); line <= 0 leaves the line out.
[[noreturn]] void fail_at(const std::filesystem::path& file, int line, std::string_view message);

}  // namespace hypotrack
