#include "hypotrack/util/error.hpp"

#include <fmt/format.h>

namespace hypotrack {
namespace {

// The length of the UTF-8 sequence starting at text[i] (a printable character), or 0.
std::size_t utf8_length(std::string_view text, std::size_t i) {
  const auto byte = [&](std::size_t k) { return static_cast<unsigned char>(text[k]); };
  const unsigned char lead = byte(i);
  if (lead >= 0x20 && lead < 0x7F) return 1;
  const std::size_t n = lead >= 0xC2 && lead <= 0xDF ? 2 : lead >= 0xE0 && lead <= 0xEF ? 3 : lead >= 0xF0 && lead <= 0xF4 ? 4 : 0;
  if (n == 0 || i + n > text.size()) return 0;
  for (std::size_t k = 1; k < n; ++k)
    if ((byte(i + k) & 0xC0) != 0x80) return 0;
  // Overlong forms, UTF-16 surrogates and code points past U+10FFFF.
  if ((lead == 0xE0 && byte(i + 1) < 0xA0) || (lead == 0xED && byte(i + 1) >= 0xA0) ||
      (lead == 0xF0 && byte(i + 1) < 0x90) || (lead == 0xF4 && byte(i + 1) >= 0x90))
    return 0;
  return n;
}

// The end of the last whole character at or before `at`.
std::size_t boundary(const std::string& text, std::size_t at) {
  while (at > 0 && (static_cast<unsigned char>(text[at]) & 0xC0) == 0x80) --at;
  return at;
}

}  // namespace

std::string printable(std::string_view message) {
  std::string out;
  out.reserve(message.size());
  for (std::size_t i = 0; i < message.size();) {
    if (const std::size_t n = utf8_length(message, i)) {
      out.append(message.substr(i, n));
      i += n;
    } else {
      out += fmt::format("\\x{:02x}", static_cast<unsigned char>(message[i]));
      ++i;
    }
  }
  if (out.size() <= kMaxMessageBytes) return out;
  // The start names the file and the line, the end usually says what is wrong.
  constexpr std::size_t kTail = kMaxMessageBytes / 8;
  const std::size_t head = boundary(out, kMaxMessageBytes - kTail - 16), tail = boundary(out, out.size() - kTail);
  return fmt::format("{} [... {} bytes ...] {}", out.substr(0, head), tail - head, out.substr(tail));
}

void fail_at(const std::filesystem::path& file, int line, std::string_view message) {
  if (line > 0) throw Error(fmt::format("{}:{}: {}", file.string(), line, message));
  throw Error(fmt::format("{}: {}", file.string(), message));
}

}  // namespace hypotrack
