#include "cli/schema_options.hpp"

#include <fmt/format.h>

#include "hypotrack/batch/track_runner.hpp"
#include "hypotrack/util/error.hpp"

namespace hypotrack::cli {
namespace {

template <class T>
constexpr SchemaFlags::Kind kind_of() {
  using K = SchemaFlags::Kind;
  if constexpr (std::is_same_v<T, bool> || std::is_same_v<T, ConstNegated>) return K::Bool;
  else if constexpr (std::is_same_v<T, nlohmann::json>) return K::Json;
  else if constexpr (std::is_same_v<T, std::vector<std::string>>) return K::CommaList;   // cameras: cam1,cam3
  else if constexpr (std::is_same_v<T, std::vector<std::filesystem::path>>) return K::List;
  else if constexpr (std::is_arithmetic_v<T> || std::is_same_v<T, std::optional<double>>) return K::Number;
  else return K::Text;
}

// The visitor that adds each field it is handed (the defaults: a default-constructed struct).
auto adder(SchemaFlags& flags, CLI::App& cmd, const std::string& prefix, bool bench_only) {
  return [&flags, &cmd, prefix, bench_only](const OptionField& f, const auto& default_value) {
    if (bench_only && !f.bench) return;
    using T = std::decay_t<decltype(default_value)>;
    flags.add(cmd, prefix, std::string(f.key), std::string(f.help), kind_of<T>(), option_value(default_value));
  };
}

}  // namespace

std::shared_ptr<SchemaFlags> SchemaFlags::run(CLI::App& cmd) {
  auto flags = std::make_shared<SchemaFlags>();
  const batch::RunOptions defaults;
  batch::visit_run_options(defaults, adder(*flags, cmd, "", false));
  return flags;
}

std::shared_ptr<SchemaFlags> SchemaFlags::bench(CLI::App& cmd) {
  auto flags = std::make_shared<SchemaFlags>();
  const batch::RunOptions defaults;
  batch::visit_run_options(defaults, adder(*flags, cmd, "track-", true));
  return flags;
}

void SchemaFlags::add(CLI::App& cmd, const std::string& prefix, const std::string& key, const std::string& help, Kind kind,
                      const nlohmann::json& default_value) {
  auto flag = std::make_unique<Flag>();
  flag->key = key;
  flag->kind = kind;
  const std::string name = "--" + prefix + key;
  if (kind == Kind::Bool) {
    flag->option = cmd.add_flag(name, flag->on, fmt::format("{} (default: {})", help, default_value.get<bool>() ? "on" : "off"));
    flag->negative = cmd.add_flag(fmt::format("--{}no-{}", prefix, key), flag->off, "not " + name);
  } else {
    const std::string shown = default_value.is_null() ? help
                              : default_value.is_string() ? fmt::format("{} (default: {})", help, default_value.get<std::string>())
                                                          : fmt::format("{} (default: {})", help, default_value.dump());
    if (kind == Kind::List || kind == Kind::CommaList) {
      flag->option = cmd.add_option(name, flag->list, shown);
      if (kind == Kind::CommaList) flag->option->delimiter(',');
    } else {
      flag->option = cmd.add_option(name, flag->text, shown);
    }
  }
  flags_.push_back(std::move(flag));
}

nlohmann::json SchemaFlags::given() const {
  nlohmann::json out = nlohmann::json::object();
  for (const auto& f : flags_) {
    if (f->option->count() == 0 && (!f->negative || f->negative->count() == 0)) continue;
    switch (f->kind) {
      case Kind::Bool: out[f->key] = f->negative->count() == 0; break;
      case Kind::List:
      case Kind::CommaList: out[f->key] = f->list; break;
      case Kind::Text: out[f->key] = f->text; break;
      case Kind::Number: {
        // A number as JSON reads it; anything else stays text, which the reader refuses naming the key.
        const auto number = nlohmann::json::parse(f->text, nullptr, false);
        out[f->key] = number.is_number() ? number : nlohmann::json(f->text);
        break;
      }
      case Kind::Json:
        try {
          out[f->key] = nlohmann::json::parse(f->text);
        } catch (const nlohmann::json::exception&) {
          throw Error(fmt::format("{}: '{}' is not JSON", f->key, f->text));
        }
        break;
    }
  }
  return out;
}

}  // namespace hypotrack::cli
