#pragma once
// The YAML files hypotrack reads all go through here. (Private: yaml-cpp stays out of the
// public headers.)
#include <filesystem>
#include <string>
#include <string_view>
#include <yaml-cpp/yaml.h>

namespace hypotrack {

// Deeper nesting is no hypotrack file; more nodes, counting every use of an alias, is an
// alias bomb (a billion-laughs document) and not a real file either.
constexpr int kMaxYamlDepth = 64;
constexpr std::size_t kMaxYamlNodes = std::size_t{1} << 22;

// `text` (the whole of `file`) as a node tree. A parse error is Error("<file>:<line>: <what>"),
// and so is a tree that a walk over it would not survive: an alias inside the node it names
// (`&a [*a]` makes a cycle), nesting deeper than kMaxYamlDepth, or more than kMaxYamlNodes nodes.
YAML::Node load_yaml(std::string_view text, const std::filesystem::path& file);

// YAML allows a map or a list as a key (`? [a]: 1`), and yaml-cpp's as<std::string>() on one
// throws its TypedBadConversion, which is not an Error: every parser takes its keys through here.
// The key's text ("null" for an empty key, as yaml-cpp reads it); a map or a list is
// Error("<file>:<line>: a key must be a plain name, not a map or a list").
std::string yaml_key(const YAML::Node& key, const std::filesystem::path& file);

}  // namespace hypotrack
