#include "hypotrack/track/options_schema.hpp"

#include <limits>
#include <algorithm>
#include <cmath>
#include <fmt/format.h>

#include "hypotrack/observe/observer.hpp"

namespace hypotrack {
namespace {

template <typename T>
T get_as(const nlohmann::json& value, const OptionField& field, const char* what) {
  try {
    return value.get<T>();
  } catch (const nlohmann::json::exception&) {
    throw Error(fmt::format("{}: expected {}", field.key, what));
  }
}

// A list of strings; YAML's numbers (a camera's number) as their text.
std::vector<std::string> string_list(const nlohmann::json& value, const OptionField& field, const char* what) {
  if (!value.is_array() || value.empty()) throw Error(fmt::format("{}: expected {}", field.key, what));
  std::vector<std::string> out;
  for (const auto& v : value) {
    if (v.is_string()) out.push_back(v.get<std::string>());
    else if (v.is_number_integer()) out.push_back(std::to_string(v.get<long long>()));
    else throw Error(fmt::format("{}: expected {}", field.key, what));
  }
  return out;
}

nlohmann::json path_value(const std::filesystem::path& p) { return p.empty() ? nlohmann::json(nullptr) : nlohmann::json(p.string()); }

}  // namespace

std::string OptionField::summary_key() const {
  if (!summary.empty()) return std::string(summary);
  std::string out(key);
  std::replace(out.begin(), out.end(), '-', '_');
  return out;
}

void read_option(const nlohmann::json& value, const OptionField& field, std::string& out) {
  out = get_as<std::string>(value, field, field.choices.empty() ? "a string" : "a name");
}
void read_option(const nlohmann::json& value, const OptionField& field, int& out) {
  if (!value.is_number_integer()) throw Error(fmt::format("{}: expected an integer", field.key));
  // nlohmann's get<int> wraps a wider integer (99999999999 would become 1215752191).
  const bool fits = value.is_number_unsigned() ? value.get<std::uint64_t>() <= std::numeric_limits<int>::max()
                                               : value.get<std::int64_t>() >= std::numeric_limits<int>::min() &&
                                                     value.get<std::int64_t>() <= std::numeric_limits<int>::max();
  if (!fits) throw Error(fmt::format("{}: {} is out of range (an integer of at most {})", field.key, value.dump(),
                                     std::numeric_limits<int>::max()));
  out = value.get<int>();
}
void read_option(const nlohmann::json& value, const OptionField& field, std::uint64_t& out) {
  if (!value.is_number_integer() || (!value.is_number_unsigned() && value.get<long long>() < 0))
    throw Error(fmt::format("{}: expected a non-negative integer", field.key));
  out = value.get<std::uint64_t>();
}
void read_option(const nlohmann::json& value, const OptionField& field, double& out) {
  if (!value.is_number()) throw Error(fmt::format("{}: expected a number", field.key));
  out = value.get<double>();
}
void read_option(const nlohmann::json& value, const OptionField& field, std::optional<double>& out) {
  double v = 0;
  read_option(value, field, v);
  out = v;
}
void read_option(const nlohmann::json& value, const OptionField& field, bool& out) {
  out = get_as<bool>(value, field, "true or false");
}
void read_option(const nlohmann::json& value, const OptionField& field, Negated out) {
  out.value = !get_as<bool>(value, field, "true or false");
}
void read_option(const nlohmann::json& value, const OptionField& field, cv::Size& out) {
  out = parse_work_size(get_as<std::string>(value, field, "\"WxH\""), field.key);
}
void read_option(const nlohmann::json& value, const OptionField& field, nlohmann::json& out) {
  if (!value.is_object()) throw Error(fmt::format("{}: expected a map of the optimiser's Options fields", field.key));
  out = value;
}
void read_option(const nlohmann::json& value, const OptionField& field, std::filesystem::path& out) {
  out = get_as<std::string>(value, field, "a file name");
}
void read_option(const nlohmann::json& value, const OptionField& field, std::vector<std::filesystem::path>& out) {
  const auto names = string_list(value, field, "a list of file names, one per video");
  out.assign(names.begin(), names.end());
}
void read_option(const nlohmann::json& value, const OptionField& field, std::vector<std::string>& out) {
  out = string_list(value, field, "a list of camera names or numbers");
}

nlohmann::json option_value(const std::string& v) { return v; }
nlohmann::json option_value(int v) { return v; }
nlohmann::json option_value(std::uint64_t v) { return v; }
nlohmann::json option_value(double v) { return v; }
nlohmann::json option_value(const std::optional<double>& v) { return v ? nlohmann::json(*v) : nlohmann::json(nullptr); }
nlohmann::json option_value(bool v) { return v; }
nlohmann::json option_value(ConstNegated v) { return !v.value; }
nlohmann::json option_value(Negated v) { return !v.value; }
nlohmann::json option_value(const cv::Size& v) { return v.width > 0 ? nlohmann::json{v.width, v.height} : nlohmann::json(nullptr); }
nlohmann::json option_value(const nlohmann::json& v) { return v; }
nlohmann::json option_value(const std::filesystem::path& v) { return path_value(v); }
nlohmann::json option_value(const std::vector<std::filesystem::path>& v) {
  if (v.empty()) return nullptr;
  nlohmann::json out = nlohmann::json::array();
  for (const auto& p : v) out.push_back(p.string());
  return out;
}
nlohmann::json option_value(const std::vector<std::string>& v) { return v.empty() ? nlohmann::json(nullptr) : nlohmann::json(v); }

void check_option(const OptionField& field, const std::string& v) {
  if (field.choices.empty() || std::find(field.choices.begin(), field.choices.end(), v) != field.choices.end()) return;
  throw Error(fmt::format("{}: '{}' is not one of {}", field.key, v, fmt::join(field.choices, ", ")));
}

void check_option(const OptionField& field, double v) {
  if (!field.range) return;
  const OptionRange& r = *field.range;
  const bool low = r.min_open ? v > r.min : v >= r.min, high = r.max_open ? v < r.max : v <= r.max;
  if (low && high && std::isfinite(v)) return;
  if (std::isinf(r.max))
    throw Error(fmt::format("{}: {} must be {} {}", field.key, v, r.min_open ? ">" : "at least", r.min));
  throw Error(fmt::format("{}: {} must be in {}{}, {}{}", field.key, v, r.min_open ? '(' : '[', r.min, r.max, r.max_open ? ')' : ']'));
}

void check_option(const OptionField& field, const std::optional<double>& v) {
  if (v) check_option(field, *v);
}

TrackerOptions tracker_options(const nlohmann::json& given) {
  TrackerOptions o;
  read_options(given, [&](auto&& visit) { visit_tracker_options(o, visit); });
  return o;
}

}  // namespace hypotrack
