#include "util/yaml_key.hpp"

#include "hypotrack/util/error.hpp"

namespace hypotrack {

std::string yaml_key(const YAML::Node& key, const std::filesystem::path& file) {
  if (key.IsMap() || key.IsSequence()) fail_at(file, key.Mark().line + 1, "a key must be a plain name, not a map or a list");
  return key.as<std::string>();
}

}  // namespace hypotrack
