#include "hypotrack/util/error.hpp"

#include <fmt/format.h>

namespace hypotrack {

void fail_at(const std::filesystem::path& file, int line, std::string_view message) {
  if (line > 0) throw Error(fmt::format("{}:{}: {}", file.string(), line, message));
  throw Error(fmt::format("{}: {}", file.string(), message));
}

}  // namespace hypotrack
