#include "hypotrack/batch/manifest.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <fmt/format.h>
#include <map>
#include <regex>
#include <set>
#include <yaml-cpp/yaml.h>

#include "hypotrack/util/error.hpp"
#include "hypotrack/util/text_file.hpp"
#include "util/yaml_key.hpp"

namespace hypotrack::batch {
namespace fs = std::filesystem;
namespace {

// YAML scalars carry no type; a manifest's scalars become JSON numbers, booleans or null the
// way YAML 1.2's core schema reads them, so YAML and JSON manifests mean the same.
nlohmann::json scalar_to_json(const std::string& s) {
  if (s == "true" || s == "True") return true;
  if (s == "false" || s == "False") return false;
  if (s == "null" || s == "~" || s.empty()) return nullptr;
  try {
    std::size_t used = 0;
    const long long i = std::stoll(s, &used);
    if (used == s.size()) return i;
    // std::stod also reads "nan", "inf" and hex floats, which YAML's core schema does not.
    const double d = std::stod(s, &used);
    if (used == s.size() && std::isfinite(d) && s.find_first_of("xXnN") == std::string::npos) return d;
  } catch (const std::exception&) {
  }
  return s;
}

nlohmann::json yaml_to_json(const YAML::Node& node, const fs::path& file) {
  switch (node.Type()) {
    case YAML::NodeType::Sequence: {
      auto out = nlohmann::json::array();
      for (const auto& item : node) out.push_back(yaml_to_json(item, file));
      return out;
    }
    case YAML::NodeType::Map: {
      auto out = nlohmann::json::object();
      for (const auto& kv : node) {
        const auto key = yaml_key(kv.first, file);
        if (out.contains(key)) fail_at(file, kv.first.Mark().line + 1, fmt::format("duplicate key '{}'", key));
        out[key] = yaml_to_json(kv.second, file);
      }
      return out;
    }
    case YAML::NodeType::Scalar:
      // A quoted scalar ("0:10", "007") stays a string.
      return node.Tag() == "!" ? nlohmann::json(node.Scalar()) : scalar_to_json(node.Scalar());
    default:
      return nullptr;
  }
}

struct Place {
  const fs::path& manifest;
  std::string where;   // "sequences[2] (walk_b)"
  [[noreturn]] void fail(const std::string& key, const std::string& message) const {
    throw Error(fmt::format("{}: {}{}{}: {}", manifest.string(), where, where.empty() ? "" : ".", key, message));
  }
};

std::string require_string(const nlohmann::json& seq, const std::string& key, const Place& at) {
  if (!seq.contains(key)) at.fail(key, "missing");
  if (!seq[key].is_string() || seq[key].get<std::string>().empty()) at.fail(key, "expected a non-empty string");
  return seq[key].get<std::string>();
}

fs::path existing_file(const std::string& text, const fs::path& base, const std::string& key, const Place& at) {
  const fs::path p = (fs::path(text).is_absolute() ? fs::path(text) : base / text).lexically_normal();
  std::error_code ec;
  if (!fs::exists(fs::symlink_status(p, ec))) at.fail(key, "file not found: " + p.string());
  try {
    check_regular_file(p, "regular");   // a folder, a device, a symbolic link loop: the reason
  } catch (const Error& e) {
    at.fail(key, e.what());
  }
  return p;
}

// Ground truth: a synth folder (its markers.jsonl), a markers .jsonl, or a BVH whose frame k is
// the videos' frame k.
fs::path truth_file(const std::string& text, const fs::path& base, const Place& at) {
  fs::path p = (fs::path(text).is_absolute() ? fs::path(text) : base / text).lexically_normal();
  if (p.filename().empty()) p = p.parent_path();   // "synth/"
  std::error_code ec;
  if (fs::is_directory(p, ec)) {
    if (!fs::is_regular_file(p / "markers.jsonl", ec)) at.fail("truth", "folder without markers.jsonl: " + p.string());
    return p / "markers.jsonl";
  }
  if (p.extension() != ".bvh" && p.extension() != ".jsonl")
    at.fail("truth", "'" + text + "': expected a synth folder, a markers .jsonl or a .bvh");
  return existing_file(text, base, "truth", at);
}

bool valid_name(const std::string& name) {
  return !name.empty() && name[0] != '.' &&
         std::all_of(name.begin(), name.end(), [](unsigned char c) { return std::isalnum(c) || c == '_' || c == '-' || c == '.'; });
}

// The names batch itself writes in the output folder (besides .batch/): no sequence may take
// one, on a file system that ignores case either.
bool reserved_name(std::string name) {
  std::transform(name.begin(), name.end(), name.begin(), [](unsigned char c) { return std::tolower(c); });
  static const std::regex shard_summary(R"(summary-\d+-of-\d+\.json)");
  return name == "summary.json" || name == "report.html" || name == "slurm" || std::regex_match(name, shard_summary);
}

SequenceSpec parse_sequence(const nlohmann::json& seq, const nlohmann::json& defaults, const fs::path& base, Place at) {
  if (!seq.is_object()) at.fail("", "expected a map");
  SequenceSpec spec;
  spec.name = require_string(seq, "name", at);
  at.where += " (" + spec.name + ")";
  if (!valid_name(spec.name))
    at.fail("name", "'" + spec.name + "' is not a folder name (letters, digits, '_', '-', '.', not starting with '.')");
  if (reserved_name(spec.name))
    at.fail("name", "'" + spec.name + "' is batch's own (summary.json, report.html, summary-I-of-N.json, slurm): choose another name");
  static const std::set<std::string> known = {"name", "videos", "calib", "init", "skeleton", "frames", "truth", "options"};
  for (const auto& [key, value] : seq.items())
    if (!known.contains(key)) at.fail(key, "unknown key (expected name, videos, calib, init, skeleton, frames, truth, options)");
  if (!seq.contains("videos")) at.fail("videos", "missing");
  const auto& videos = seq["videos"];
  if (!videos.is_array() || videos.empty()) at.fail("videos", "expected a non-empty list of video files");
  for (std::size_t v = 0; v < videos.size(); ++v) {
    const auto key = fmt::format("videos[{}]", v);
    if (!videos[v].is_string()) at.fail(key, "expected a file name");
    spec.videos.push_back(existing_file(videos[v].get<std::string>(), base, key, at));
  }
  spec.calib = existing_file(require_string(seq, "calib", at), base, "calib", at);
  // No init: the sequence's first pose is found on its first frame (init/initialise.hpp).
  const auto init = seq.contains("init") ? require_string(seq, "init", at) : std::string();
  const auto colon = init.rfind(':');
  if (init.empty()) {
  } else if (colon != std::string::npos && fs::path(init.substr(0, colon)).extension() == ".bvh") {
    const auto frame = init.substr(colon + 1);
    const auto [end, ec] = std::from_chars(frame.data(), frame.data() + frame.size(), spec.init_frame);
    if (frame.empty() || ec != std::errc() || end != frame.data() + frame.size() || spec.init_frame < 0)
      at.fail("init", "'" + init + "': expected FILE.bvh:FRAME with FRAME a frame index");
    spec.init_file = existing_file(init.substr(0, colon), base, "init", at);
  } else if (fs::path(init).extension() == ".json") {
    spec.init_file = existing_file(init, base, "init", at);
  } else {
    at.fail("init", "'" + init + "': expected FILE.bvh:FRAME or a pose .json");
  }
  if (seq.contains("skeleton")) spec.skeleton = existing_file(require_string(seq, "skeleton", at), base, "skeleton", at);
  if (seq.contains("truth")) spec.truth = truth_file(require_string(seq, "truth", at), base, at);
  if (seq.contains("frames")) {
    if (!seq["frames"].is_string()) at.fail("frames", "expected \"A:B[:STEP]\" (quote it in YAML)");
    try {
      spec.frames = parse_frame_range(seq["frames"].get<std::string>());
    } catch (const Error& e) {
      at.fail("frames", e.what());
    }
  }
  spec.options = defaults;
  if (seq.contains("options")) {
    if (!seq["options"].is_object()) at.fail("options", "expected a map of track options");
    spec.options.update(seq["options"]);
  }
  return spec;
}

}  // namespace

Manifest parse_manifest(const std::string& text, const fs::path& path) {
  Manifest m;
  m.path = fs::absolute(path).lexically_normal();
  nlohmann::json doc;
  if (m.path.extension() != ".json") {
    doc = yaml_to_json(load_yaml(text, m.path), m.path);
  } else {
    try {
      doc = nlohmann::json::parse(text);
    } catch (const nlohmann::json::exception& e) {
      fail_at(m.path, 0, std::string("cannot parse: ") + e.what());
    }
  }
  const Place top{m.path, ""};
  if (!doc.is_object()) top.fail("", "expected a map with 'defaults' and 'sequences'");
  for (const auto& [key, value] : doc.items())
    if (key != "defaults" && key != "sequences") top.fail(key, "unknown key (expected defaults, sequences)");
  if (doc.contains("defaults")) {
    if (!doc["defaults"].is_object()) top.fail("defaults", "expected a map of track options");
    m.defaults = doc["defaults"];
  }
  if (!doc.contains("sequences") || !doc["sequences"].is_array() || doc["sequences"].empty())
    top.fail("sequences", "expected a non-empty list of sequences");
  std::map<std::string, std::size_t> folders;   // lower-cased: outputs must differ on any file system
  const auto base = m.path.parent_path();
  for (std::size_t i = 0; i < doc["sequences"].size(); ++i) {
    const Place at{m.path, fmt::format("sequences[{}]", i)};
    auto spec = parse_sequence(doc["sequences"][i], m.defaults, base, at);
    std::string folder = spec.name;
    std::transform(folder.begin(), folder.end(), folder.begin(), [](unsigned char c) { return std::tolower(c); });
    if (const auto [it, fresh] = folders.emplace(folder, i); !fresh)
      Place{m.path, at.where + " (" + spec.name + ")"}.fail(
          "name", fmt::format("output folder '{}' is also sequences[{}]'s", spec.name, it->second));
    m.sequences.push_back(std::move(spec));
  }
  return m;
}

Manifest read_manifest(const fs::path& path) {
  return parse_manifest(read_text_file(path, text_kind::kManifest), path);
}

}  // namespace hypotrack::batch
