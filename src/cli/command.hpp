#pragma once
// Each src/cli/cmd_*.cpp registers its subcommand with a static CommandRegistrar, so commands
// are added without touching main.cpp. Commands throw hypotrack::Error for bad input; main
// prints the one-line reason and exits non-zero. The CLI is a unity build (CMakeLists.txt): a
// name at namespace scope, in an anonymous namespace too, must not repeat across src/cli/*.cpp.
#include <CLI/CLI.hpp>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>

namespace hypotrack::cli {

using CommandSetup = std::function<void(CLI::App& app)>;

struct CommandRegistrar {
  // `order` fixes the position in --help; each command has its own (the unity build does not
  // keep the files' initialisation order, so ties would not keep theirs).
  CommandRegistrar(int order, CommandSetup setup);
};

// Prints `json` (one object on stdout) when `as_json`, else `text`.
void emit(bool as_json, const nlohmann::json& json, const std::string& text);

}  // namespace hypotrack::cli
