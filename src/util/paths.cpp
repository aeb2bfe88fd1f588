#include "hypotrack/util/paths.hpp"

#include <cstdlib>

namespace hypotrack {

std::filesystem::path data_dir() {
  if (const char* env = std::getenv("HYPOTRACK_DATA"); env && *env) return env;
  if (std::filesystem::exists(HYPOTRACK_SOURCE_DATA_DIR)) return HYPOTRACK_SOURCE_DATA_DIR;
  return HYPOTRACK_INSTALLED_DATA_DIR;
}

}  // namespace hypotrack
