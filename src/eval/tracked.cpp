#include "hypotrack/eval/tracked.hpp"

#include <fmt/format.h>

#include <fstream>

#include "hypotrack/track/shape_fit.hpp"
#include "hypotrack/util/error.hpp"
#include "hypotrack/util/text_file.hpp"

namespace hypotrack {

TrackedSetup tracked_setup(const std::filesystem::path& summary_json) {
  TrackedSetup setup;
  std::error_code ec;
  if (!std::filesystem::exists(summary_json, ec)) return setup;
  const std::string text = read_text_file(summary_json, text_kind::kTrackSummary);
  try {
    const nlohmann::json j = nlohmann::json::parse(text);
    if (j.contains("cameras")) setup.cameras = j.at("cameras").get<std::vector<std::string>>();
    if (j.contains("body") && j.at("body").is_string()) setup.body = j.at("body").get<std::string>();
    if (j.contains("shape_fit") && j.at("shape_fit").is_object()) setup.shape = j.at("shape_fit").at("shape");
  } catch (const nlohmann::json::exception& e) {
    throw Error(fmt::format("{}: not a track summary ({})", summary_json.string(), e.what()));
  }
  return setup;
}

BodyModel tracked_body(const Skeleton& skeleton, const std::filesystem::path& mapping, const nlohmann::json& shape,
                       const std::filesystem::path& summary_json) {
  BodyModel body = build_body_model(skeleton, mapping);
  if (shape.is_null()) return body;
  std::vector<PartShape> parts(body.parts.size());
  try {
    for (std::size_t p = 0; p < body.parts.size(); ++p) {
      const auto it = shape.find(body.parts[p].name);
      if (it == shape.end()) continue;
      const auto r = it->at("radius").get<std::vector<double>>();
      const auto t = it->at("shift").get<std::vector<double>>();
      if (r.size() != 2 || t.size() != 3) throw Error("radius needs 2 values and shift 3");
      parts[p] = {{r[0], r[1]}, it->at("length").get<double>(), {t[0], t[1], t[2]}};
    }
  } catch (const std::exception& e) {
    throw Error(fmt::format("{}: shape_fit.shape: {}", summary_json.string(), e.what()));
  }
  return shaped_body(body, parts);
}

std::vector<int> tracked_frames(const std::filesystem::path& jsonl) {
  std::error_code ec;
  if (!std::filesystem::exists(jsonl, ec)) throw Error(fmt::format("{}: no such file (is it a hypotrack track folder?)", jsonl.string()));
  std::ifstream in = open_text_file(jsonl, text_kind::kRecords);
  std::vector<int> frames;
  int line_no = 0;
  for (std::string line; read_record_line(in, line, jsonl, line_no + 1, text_kind::kRecords);) {
    ++line_no;
    try {
      const nlohmann::json j = nlohmann::json::parse(line);
      frames.push_back(j.at("frame").get<int>());
    } catch (const nlohmann::json::exception& e) {
      throw Error(fmt::format("{}:{}: not a frames.jsonl line ({})", jsonl.string(), line_no, e.what()));
    }
    if (frames.size() > 1 && frames.back() <= frames[frames.size() - 2])
      throw Error(fmt::format("{}:{}: frame {} does not follow frame {}", jsonl.string(), line_no, frames.back(),
                              frames[frames.size() - 2]));
  }
  if (frames.empty()) throw Error(fmt::format("{}: no tracked frames", jsonl.string()));
  return frames;
}

}  // namespace hypotrack
