// hypotrack: the command line. Subcommands live in cmd_*.cpp and register themselves.
#include <algorithm>
#include <charconv>
#include <cstdint>
#include <limits>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <string>
#include <utility>
#include <vector>

#include "cli/command.hpp"
#include "hypotrack/util/error.hpp"

namespace hypotrack::cli {
namespace {

std::vector<std::pair<int, CommandSetup>>& registry() {
  static std::vector<std::pair<int, CommandSetup>> commands;
  return commands;
}

// CLI11 reads "nan", "inf" and 1e999 into a double and its Range lets NaN through, so every
// floating-point option of every command refuses a value that is not a finite number, and
// every unsigned one a value that is not a whole number in its range.
void require_finite(CLI::App& app) {
  static const CLI::Validator finite(
      [](std::string& text) {
        double v = 0.0;
        if (CLI::detail::lexical_cast(text, v) && !std::isfinite(v)) return "'" + text + "' is not a finite number";
        return std::string();
      },
      "");
  // CLI11 reads "-1" into an unsigned option as its largest value, and saturates past 2^64.
  static const CLI::Validator unsigned_value(
      [](std::string& text) {
        std::uint64_t v = 0;
        const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
        if (ec != std::errc() || end != text.data() + text.size())
          return "'" + text + "' is not a whole number from 0 to " + std::to_string(std::numeric_limits<std::uint64_t>::max());
        return std::string();
      },
      "");
  for (CLI::Option* option : app.get_options()) {
    if (option->get_type_name().starts_with("FLOAT")) option->check(finite);
    if (option->get_type_name().starts_with("UINT")) option->check(unsigned_value);
  }
  for (CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; })) require_finite(*sub);
}

}  // namespace

CommandRegistrar::CommandRegistrar(int order, CommandSetup setup) { registry().emplace_back(order, std::move(setup)); }

void emit(bool as_json, const nlohmann::json& json, const std::string& text) {
  if (as_json) {
    std::cout << json.dump() << '\n';
  } else {
    std::cout << text;
    if (!text.empty() && text.back() != '\n') std::cout << '\n';
  }
}

}  // namespace hypotrack::cli

int main(int argc, char** argv) {
  using namespace hypotrack::cli;
  CLI::App app{"hypotrack: model-based 3D human body tracking with batched GPU likelihoods"};
  app.set_version_flag("--version", std::string("hypotrack ") + HYPOTRACK_VERSION);
  app.require_subcommand(1);
  auto& commands = registry();
  std::stable_sort(commands.begin(), commands.end(), [](auto& a, auto& b) { return a.first < b.first; });
  for (auto& [order, setup] : commands) setup(app);
  require_finite(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);
    std::cerr << "hypotrack: error: " << hypotrack::printable(e.what()) << '\n';
    return 2;
  } catch (const hypotrack::Error& e) {
    std::cerr << "hypotrack: error: " << e.what() << '\n';
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "hypotrack: internal error: " << hypotrack::printable(e.what()) << '\n';
    return 3;
  }
  return 0;
}
