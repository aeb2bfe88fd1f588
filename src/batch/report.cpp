#include "hypotrack/batch/report.hpp"

#include <algorithm>
#include <functional>
#include <fmt/format.h>
#include <set>

#include "hypotrack/util/atomic_file.hpp"
#include "hypotrack/util/error.hpp"
#include "hypotrack/util/text_file.hpp"

namespace hypotrack::batch {
namespace fs = std::filesystem;
namespace {

std::string escape(const std::string& s) {
  std::string out;
  for (const char c : s) {
    switch (c) {
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '&': out += "&amp;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

// A small line chart as inline SVG: y against x, axes labelled with their ranges.
std::string svg_line(const std::vector<std::pair<double, double>>& points, const std::string& x_label, const std::string& y_label) {
  constexpr double w = 420, h = 160, left = 56, bottom = 30, top = 10, right = 10;
  double x0 = points.front().first, x1 = x0, y1 = 0;
  for (const auto& [x, y] : points) {
    x0 = std::min(x0, x);
    x1 = std::max(x1, x);
    y1 = std::max(y1, y);
  }
  if (x1 <= x0) x1 = x0 + 1;
  if (y1 <= 0) y1 = 1;
  std::string line;
  for (const auto& [x, y] : points)
    line += fmt::format("{:.1f},{:.1f} ", left + (x - x0) / (x1 - x0) * (w - left - right), top + (1 - y / y1) * (h - top - bottom));
  return fmt::format(
      "<svg xmlns='http://www.w3.org/2000/svg' width='{0}' height='{1}' font-size='10'>"
      "<rect x='{2}' y='{3}' width='{4}' height='{5}' fill='none' stroke='#999'/>"
      "<polyline fill='none' stroke='#1f77b4' stroke-width='1.5' points='{6}'/>"
      "<text x='{2}' y='{7}'>{8:g}</text><text x='{9}' y='{7}' text-anchor='end'>{10:g}</text>"
      "<text x='{11}' y='{7}' text-anchor='middle'>{12}</text>"
      "<text x='{13}' y='{3}' text-anchor='end' dy='8'>{14:.3g}</text><text x='{13}' y='{15}' text-anchor='end'>0</text>"
      "<text x='10' y='{16}' transform='rotate(-90 10 {16})' text-anchor='middle'>{17}</text></svg>",
      w, h, left, top, w - left - right, h - top - bottom, line, h - 8, x0, w - right, x1, (left + w - right) / 2,
      escape(x_label), left - 4, y1, h - bottom, (top + h - bottom) / 2, escape(y_label));
}

}  // namespace

nlohmann::json combine_summaries(const std::vector<nlohmann::json>& shards) {
  if (shards.empty()) throw Error("batch report: no summaries to merge");
  const auto& first = shards.front();
  const int count = first["shard"]["count"].get<int>();
  std::set<int> seen;
  std::vector<nlohmann::json> sequences;
  double wall_s = 0, peak_rss_mib = 0;
  long frames = 0;
  for (const auto& s : shards) {
    if (s["manifest"] != first["manifest"] || s["runner"] != first["runner"] || s["shard"]["count"].get<int>() != count)
      throw Error(fmt::format("batch report: summaries of different batches ({} shard {}/{} and {} shard {}/{})",
                              first["manifest"].get<std::string>(), first["shard"]["index"].get<int>(), count,
                              s["manifest"].get<std::string>(), s["shard"]["index"].get<int>(), s["shard"]["count"].get<int>()));
    if (!seen.insert(s["shard"]["index"].get<int>()).second)
      throw Error(fmt::format("batch report: shard {}/{} given twice", s["shard"]["index"].get<int>(), count));
    for (const auto& r : s["sequences"]) sequences.push_back(r);
    wall_s = std::max(wall_s, s["wall_s"].get<double>());
    peak_rss_mib = std::max(peak_rss_mib, s["peak_rss_mib"].get<double>());
    frames += s["frames_tracked"].get<long>();
  }
  std::sort(sequences.begin(), sequences.end(), [](const auto& a, const auto& b) { return a["index"] < b["index"]; });
  auto missing = nlohmann::json::array();
  for (int i = 0; i < count; ++i)
    if (!seen.contains(i)) missing.push_back(i);
  int done = 0, failed = 0, skipped = 0, with_truth = 0;
  double track_s = 0, overhead_s = 0, checkpoint_ms_max = 0, error_sum_mm = 0, pa_error_sum_mm = 0;
  double track_cpu_s = 0, overhead_cpu_s = 0, checkpoint_ms_sum = 0, checkpoint_cpu_ms_max = 0;
  long checkpoints = 0;
  long truth_frames = 0;
  for (const auto& r : sequences) {
    if (r["status"] == "failed") {
      ++failed;
      continue;
    }
    ++done;
    if (r.contains("error")) {   // MPJPE is a mean over frames: weight each sequence by its frames
      ++with_truth;
      truth_frames += r["frames"].get<long>();
      error_sum_mm += r["error"]["mpjpe_mm"].get<double>() * r["frames"].get<double>();
      pa_error_sum_mm += r["error"]["pa_mpjpe_mm"].get<double>() * r["frames"].get<double>();
    }
    if (r["skipped"] == true) {
      ++skipped;
      continue;
    }
    const auto& t = r["timing"];
    track_s += t["track_s"].get<double>();
    overhead_s += t["overhead_fraction"].get<double>() * t["track_s"].get<double>();
    checkpoint_ms_max = std::max(checkpoint_ms_max, t["checkpoint_ms_max"].get<double>());
    // CPU figures: absent from records written before they were (a shard of an older run).
    track_cpu_s += t.value("track_cpu_s", 0.0);
    overhead_cpu_s += t.value("overhead_cpu_s", 0.0);
    checkpoints += t["checkpoints"].get<long>();
    checkpoint_ms_sum += t["checkpoint_ms_mean"].get<double>() * t["checkpoints"].get<double>();
    checkpoint_cpu_ms_max = std::max(checkpoint_cpu_ms_max, t["checkpoint_cpu_ms_max"].get<double>());
  }
  nlohmann::json error = nullptr;
  if (with_truth > 0)
    error = {{"sequences", with_truth},
             {"frames", truth_frames},
             {"mpjpe_mm", error_sum_mm / double(truth_frames)},
             {"pa_mpjpe_mm", pa_error_sum_mm / double(truth_frames)}};
  return {{"manifest", first["manifest"]},
          {"runner", first["runner"]},
          {"shards", count},
          {"missing_shards", missing},
          {"sequences", sequences},
          {"done", done},
          {"failed", failed},
          {"skipped", skipped},
          {"frames_tracked", frames},
          {"wall_s_max_shard", wall_s},
          {"peak_rss_mib", peak_rss_mib},
          {"error", error},
          {"overhead",
           {{"fraction", track_s > 0 ? overhead_s / track_s : 0.0},
            {"cpu_fraction", track_cpu_s > 0 ? overhead_cpu_s / track_cpu_s : 0.0},
            {"checkpoints", checkpoints},
            {"checkpoint_ms_mean", checkpoints > 0 ? checkpoint_ms_sum / double(checkpoints) : 0.0},
            {"checkpoint_ms_max", checkpoint_ms_max},
            {"checkpoint_cpu_ms_max", checkpoint_cpu_ms_max}}}};
}

namespace {

// What combine_summaries and html_report read of a shard's summary, checked first: the file is
// the user's to edit, and a const nlohmann::json's operator[] on a missing key is undefined.
void check_summary_shape(const nlohmann::json& s, const fs::path& file) {
  using Is = bool (nlohmann::json::*)() const noexcept;
  const auto need = [&](const nlohmann::json& j, const char* key, Is is, const char* what, const std::string& where) {
    if (!j.is_object() || !j.contains(key) || !(j[key].*is)())
      fail_at(file, 0, fmt::format("not a batch summary: {}'{}' must be {}", where, key, what));
    return std::cref(j[key]);
  };
  const Is number = &nlohmann::json::is_number, integer = &nlohmann::json::is_number_integer,
           string = &nlohmann::json::is_string, object = &nlohmann::json::is_object, array = &nlohmann::json::is_array;
  if (!s.is_object()) fail_at(file, 0, "not a batch summary: not a JSON object");
  need(s, "manifest", string, "a string", "");
  if (!s.contains("runner")) fail_at(file, 0, "not a batch summary: 'runner' is missing");
  const nlohmann::json& shard = need(s, "shard", object, "an object", "");
  const long long count = need(shard, "count", integer, "an integer", "shard.").get().get<long long>();
  const long long index = need(shard, "index", integer, "an integer", "shard.").get().get<long long>();
  constexpr long long kMaxShards = 1 << 20;   // a Slurm array's size is far below
  if (count < 1 || count > kMaxShards || index < 0 || index >= count)
    fail_at(file, 0, fmt::format("not a batch summary: shard {}/{} (0 <= index < count <= {})", index, count, kMaxShards));
  for (const char* key : {"wall_s", "peak_rss_mib"}) need(s, key, number, "a number", "");
  need(s, "frames_tracked", integer, "an integer", "");
  const nlohmann::json& sequences = need(s, "sequences", array, "a list", "");
  for (std::size_t i = 0; i < sequences.size(); ++i) {
    const nlohmann::json& r = sequences[i];
    const std::string where = fmt::format("sequences[{}].", i);
    if (!r.is_object()) fail_at(file, 0, fmt::format("not a batch summary: sequences[{}] must be an object", i));
    need(r, "index", number, "a number", where);
    need(r, "name", string, "a string", where);
    if (need(r, "status", string, "a string", where).get() == "failed") {
      need(r, "reason", string, "a string", where);
      continue;
    }
    need(r, "frames", integer, "an integer", where);
    if (r.contains("error"))
      for (const char* key : {"mpjpe_mm", "pa_mpjpe_mm"}) need(need(r, "error", object, "an object", where), key, number, "a number", where + "error.");
    const nlohmann::json& t = need(r, "timing", object, "an object", where);
    for (const char* key : {"track_s", "overhead_fraction", "checkpoint_ms_max", "checkpoint_ms_mean", "checkpoint_cpu_ms_max"})
      need(t, key, number, "a number", where + "timing.");
    need(t, "checkpoints", integer, "an integer", where + "timing.");
    for (const char* key : {"track_cpu_s", "overhead_cpu_s"})
      if (t.contains(key)) need(t, key, number, "a number", where + "timing.");
    for (const auto& iv : need(t, "intervals", array, "a list", where + "timing.").get())
      if (!iv.is_array() || iv.size() < 2 || !std::all_of(iv.begin(), iv.end(), [](const nlohmann::json& x) { return x.is_number(); }))
        fail_at(file, 0, fmt::format("not a batch summary: {}timing.intervals must hold [frames, seconds, RSS] lists", where));
    if (r.contains("error_mm")) {
      const nlohmann::json& e = need(r, "error_mm", array, "a list", where);
      if (!std::all_of(e.begin(), e.end(), [](const nlohmann::json& x) { return x.is_number(); }))
        fail_at(file, 0, fmt::format("not a batch summary: {}error_mm must hold numbers", where));
    }
  }
}

}  // namespace

nlohmann::json merge_summary_files(const std::vector<fs::path>& dirs) {
  std::vector<nlohmann::json> shards;
  for (const auto& dir : dirs) {
    std::error_code ec;
    if (!fs::is_directory(dir, ec)) fail_at(dir, 0, "not a folder");
    std::vector<fs::path> files;
    for (const auto& e : fs::directory_iterator(dir)) {
      const auto name = e.path().filename().string();
      if (name.starts_with("summary-") && name.find("-of-") != std::string::npos && name.ends_with(".json")) files.push_back(e.path());
    }
    std::sort(files.begin(), files.end());
    for (const auto& f : files) {
      const std::string text = read_text_file(f, text_kind::kTrackSummary);
      try {
        shards.push_back(nlohmann::json::parse(text));
      } catch (const nlohmann::json::exception& e) {
        fail_at(f, 0, std::string("not a batch summary: ") + e.what());
      }
      check_summary_shape(shards.back(), f);
    }
  }
  if (shards.empty()) throw Error("batch report: no summary-*-of-*.json in the folders given");
  return combine_summaries(shards);
}

std::string html_report(const nlohmann::json& summary) {
  const nlohmann::json overall_error = summary.value("error", nlohmann::json());
  std::string rows, plots;
  for (const auto& r : summary["sequences"]) {
    const auto name = escape(r["name"].get<std::string>());
    if (r["status"] == "failed") {
      rows += fmt::format("<tr class='failed'><td>{}</td><td>failed</td><td colspan='7'>{}</td></tr>\n", name,
                          escape(r["reason"].get<std::string>()));
      continue;
    }
    const auto& t = r["timing"];
    const double track_s = t["track_s"].get<double>();
    const auto cell = [](const nlohmann::json& j, const char* key) {
      return j.is_object() && j.contains(key) ? fmt::format("{:.1f}", j[key].get<double>()) : std::string("–");
    };
    rows += fmt::format(
        "<tr><td>{}</td><td>{}</td><td>{}</td><td>{:.2f}</td><td>{:.1f}</td><td>{:.1f}</td><td>{:.2f}%</td><td>{}</td><td>{}</td>"
        "</tr>\n",
        name, r["skipped"] == true ? "done (earlier run)" : "done", r["frames"].get<int>(), track_s,
        track_s > 0 ? r["frames"].get<int>() / track_s : 0.0, t["checkpoint_ms_max"].get<double>(),
        100 * t["overhead_fraction"].get<double>(), cell(r.value("error", nlohmann::json()), "mpjpe_mm"),
        cell(r.value("memory", nlohmann::json()), "rss_at_end_mib"));
    std::vector<std::pair<double, double>> rate, rss;
    double frame = 0;
    for (const auto& iv : t["intervals"]) {
      frame += iv[0].get<double>();
      if (iv[1].get<double>() > 0) rate.emplace_back(frame, iv[0].get<double>() / iv[1].get<double>());
      if (iv.size() > 2) rss.emplace_back(frame, iv[2].get<double>());
    }
    plots += fmt::format("<h3>{}</h3>\n", name);
    if (rate.size() >= 2) plots += svg_line(rate, "frames tracked", "frames/s") + "\n";
    if (rss.size() >= 2) plots += svg_line(rss, "frames tracked", "RSS (MiB)") + "\n";
    if (r.contains("error_mm") && r["error_mm"].size() >= 2) {
      std::vector<std::pair<double, double>> error;
      for (std::size_t i = 0; i < r["error_mm"].size(); ++i) error.emplace_back(double(i), r["error_mm"][i].get<double>());
      plots += svg_line(error, "frame", "error (mm)") + "\n";
    }
  }
  return fmt::format(
      "<!DOCTYPE html>\n<html><head><meta charset='utf-8'><title>hypotrack batch report</title>\n"
      "<style>body{{font-family:sans-serif}} td,th{{padding:2px 8px;text-align:right}} td:first-child{{text-align:left}}"
      " tr.failed{{color:#b00}}</style></head><body>\n"
      "<h1>hypotrack batch</h1>\n<p>{}: {} done ({} from earlier runs), {} failed, {} frames tracked, peak RSS {:.0f} MiB, "
      "batch overhead {:.2f}% of tracking time, slowest checkpoint {:.1f} ms.{}</p>\n"
      "<table><tr><th>sequence</th><th>status</th><th>frames</th><th>track s</th><th>frames/s</th>"
      "<th>checkpoint ms (max)</th><th>overhead</th><th>MPJPE mm</th><th>RSS MiB (end)</th></tr>\n{}</table>\n{}</body></html>\n",
      escape(summary["manifest"].get<std::string>()), summary["done"].get<int>(), summary["skipped"].get<int>(),
      summary["failed"].get<int>(), summary["frames_tracked"].get<long>(), summary["peak_rss_mib"].get<double>(),
      100 * summary["overhead"]["fraction"].get<double>(), summary["overhead"]["checkpoint_ms_max"].get<double>(),
      overall_error.is_null()
          ? std::string()
          : fmt::format(" Against ground truth ({} sequences, {} frames): MPJPE {:.1f} mm, PA-MPJPE {:.1f} mm.",
                        overall_error["sequences"].get<int>(), overall_error["frames"].get<long>(),
                        overall_error["mpjpe_mm"].get<double>(), overall_error["pa_mpjpe_mm"].get<double>()),
      rows, plots);
}

void write_report(const fs::path& dir, const nlohmann::json& summary) {
  write_file_atomic(dir / "summary.json", [&](std::ostream& out) { out << summary.dump(2) << '\n'; });
  write_file_atomic(dir / "report.html", [&](std::ostream& out) { out << html_report(summary); });
}

}  // namespace hypotrack::batch
