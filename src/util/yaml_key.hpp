#pragma once
// Map keys of the YAML files hypotrack reads. YAML allows a map or a list as a key (`? [a]: 1`),
// and yaml-cpp's as<std::string>() on one throws its TypedBadConversion, which is not an Error:
// every parser takes its keys through here. (Private: yaml-cpp stays out of the public headers.)
#include <filesystem>
#include <string>
#include <yaml-cpp/yaml.h>

namespace hypotrack {

// The key's text ("null" for an empty key, as yaml-cpp reads it); a map or a list is
// Error("<file>:<line>: a key must be a plain name, not a map or a list").
std::string yaml_key(const YAML::Node& key, const std::filesystem::path& file);

}  // namespace hypotrack
