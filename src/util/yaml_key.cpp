#include "util/yaml_key.hpp"

#include <fmt/format.h>
#include <vector>

#include "hypotrack/util/error.hpp"

namespace hypotrack {
namespace {

struct TreeCheck {
  const std::filesystem::path& file;
  std::vector<YAML::Node> open;   // the collections from the root down to the current one
  std::size_t nodes = 0;

  void visit(const YAML::Node& node) {
    const int line = node.Mark().line + 1;
    if (++nodes > kMaxYamlNodes)
      fail_at(file, line, fmt::format("more than {} YAML nodes once aliases are expanded (an alias bomb?)", kMaxYamlNodes));
    if (!node.IsMap() && !node.IsSequence()) return;
    for (const auto& outer : open)
      if (outer.is(node)) fail_at(file, line, "an alias refers to a node that contains it (a self-referencing anchor)");
    if (static_cast<int>(open.size()) >= kMaxYamlDepth)
      fail_at(file, line, fmt::format("YAML nested deeper than {} levels", kMaxYamlDepth));
    open.push_back(node);
    for (const auto& item : node) {
      if (node.IsMap()) {
        visit(item.first);
        visit(item.second);
      } else {
        visit(item);
      }
    }
    open.pop_back();
  }
};

}  // namespace

YAML::Node load_yaml(std::string_view text, const std::filesystem::path& file) {
  YAML::Node root;
  try {
    root = YAML::Load(std::string(text));
  } catch (const YAML::ParserException& e) {
    fail_at(file, e.mark.line + 1, "not valid YAML: " + e.msg);
  }
  TreeCheck{file, {}, 0}.visit(root);
  return root;
}

std::string yaml_key(const YAML::Node& key, const std::filesystem::path& file) {
  if (key.IsMap() || key.IsSequence()) fail_at(file, key.Mark().line + 1, "a key must be a plain name, not a map or a list");
  return key.as<std::string>();
}

}  // namespace hypotrack
