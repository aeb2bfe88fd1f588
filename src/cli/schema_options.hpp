#pragma once
// The options schema (track/options_schema.hpp) as CLI11 flags: each field is `--<prefix><key>`
// (a bool `--<prefix><key>` and `--<prefix>no-<key>`), its help the schema's with the default
// read from a default-constructed struct. given() turns the flags given into the map of key →
// value a manifest's `options` is, so that the CLI and a manifest go through one reader
// (batch::run_options, tracker_options) and the same validation.
#include <CLI/CLI.hpp>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace hypotrack::cli {

class SchemaFlags {
public:
  // Every option of a run (batch::visit_run_options): `track`'s flags.
  static std::shared_ptr<SchemaFlags> run(CLI::App& cmd);
  // The tracker's options `bench --track` takes, as --track-<key>.
  static std::shared_ptr<SchemaFlags> bench(CLI::App& cmd);

  nlohmann::json given() const;   // throws Error for a JSON flag that is not JSON

  enum class Kind { Text, Number, Json, Bool, List, CommaList };
  struct Flag {
    std::string key;
    Kind kind = Kind::Text;
    CLI::Option* option = nullptr;
    CLI::Option* negative = nullptr;   // a bool's --no-KEY
    bool on = false, off = false;      // what CLI11 sets for a bool's two flags
    std::string text;
    std::vector<std::string> list;
  };
  // Adds one field's flag (its default value for the help: null for none).
  void add(CLI::App& cmd, const std::string& prefix, const std::string& key, const std::string& help, Kind kind,
           const nlohmann::json& default_value);

private:
  std::vector<std::unique_ptr<Flag>> flags_;   // CLI11 writes into them: stable addresses
};

}  // namespace hypotrack::cli
