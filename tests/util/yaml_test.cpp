// Every YAML file goes through load_yaml, which refuses the trees a walk over them would not
// survive: an anchor whose alias sits inside it (a cycle), nesting past kMaxYamlDepth, and an
// alias bomb.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fmt/format.h>
#include <string>

#include "hypotrack/util/error.hpp"
#include "util/yaml_key.hpp"

namespace hypotrack {
namespace {

using ::testing::HasSubstr;

std::string error_of(const std::string& text) {
  try {
    load_yaml(text, "m.yaml");
  } catch (const Error& e) {
    return e.what();
  }
  return "no error";
}

TEST(LoadYaml, ReadsAliasesThatAreNoCycle) {
  const YAML::Node root = load_yaml("a: &x [1, 2]\nb: *x\nc: {d: *x}\n", "m.yaml");
  EXPECT_EQ(root["b"][1].as<int>(), 2);
  EXPECT_EQ(root["c"]["d"][0].as<int>(), 1);
}

TEST(LoadYaml, RefusesASelfReferencingAnchor) {
  const std::string cycle = "m.yaml:1: an alias refers to a node that contains it (a self-referencing anchor)";
  EXPECT_EQ(error_of("&a [*a]\n"), cycle);
  EXPECT_EQ(error_of("&a {k: *a}\n"), cycle);
  EXPECT_EQ(error_of("&a {*a : 1}\n"), cycle);   // as a key
  EXPECT_EQ(error_of("sequences: &s [*s]\n"), cycle);
  EXPECT_THAT(error_of("a: &a\n  b:\n    - c: *a\n"), HasSubstr("a self-referencing anchor"));
}

TEST(LoadYaml, RefusesDeepNesting) {
  EXPECT_NO_THROW(load_yaml(std::string(kMaxYamlDepth - 1, '[') + std::string(kMaxYamlDepth - 1, ']'), "m.yaml"));
  EXPECT_EQ(error_of(std::string(kMaxYamlDepth + 1, '[') + std::string(kMaxYamlDepth + 1, ']')),
            "m.yaml:1: YAML nested deeper than 64 levels");
  // Far deeper is yaml-cpp's own parse error, not a stack overflow.
  EXPECT_THAT(error_of(std::string(100000, '[')), HasSubstr("m.yaml"));
}

TEST(LoadYaml, RefusesAnAliasBomb) {
  std::string bomb = "a: &a [x, x, x, x, x, x, x, x, x, x]\n";
  for (char c = 'b'; c <= 'h'; ++c) {
    const char prev = static_cast<char>(c - 1);
    bomb += fmt::format("{0}: &{0} [*{1}, *{1}, *{1}, *{1}, *{1}, *{1}, *{1}, *{1}, *{1}, *{1}]\n", c, prev);
  }
  EXPECT_THAT(error_of(bomb), HasSubstr("YAML nodes once aliases are expanded"));
}

TEST(LoadYaml, ParseErrorsNameTheFileAndLine) {
  EXPECT_EQ(error_of("a: [1\nb: 2\n"), "m.yaml:2: not valid YAML: end of sequence flow not found");
}

}  // namespace
}  // namespace hypotrack
