#include "hypotrack/io/trc.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>
#include <map>

#include "hypotrack/util/atomic_file.hpp"
#include "hypotrack/util/error.hpp"
#include "hypotrack/util/limits.hpp"
#include "hypotrack/util/text_file.hpp"

namespace hypotrack {
namespace {

// A coordinate beyond this (10 km in millimetres) is no capture: its squares would overflow errors.
constexpr double kMaxTrcValue = 1e7;

std::vector<std::string_view> split_tabs(std::string_view line) {
  std::vector<std::string_view> out;
  std::size_t start = 0;
  while (true) {
    const std::size_t tab = line.find('\t', start);
    out.push_back(line.substr(start, tab == std::string_view::npos ? std::string_view::npos : tab - start));
    if (tab == std::string_view::npos) return out;
    start = tab + 1;
  }
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\r')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\r')) s.remove_suffix(1);
  return s;
}

bool to_double(std::string_view s, double& out) {
  s = trim(s);
  if (s.empty()) return false;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
  return ec == std::errc() && end == s.data() + s.size() && std::isfinite(out);
}

bool to_int(std::string_view s, int& out) {
  s = trim(s);
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
  return !s.empty() && ec == std::errc() && end == s.data() + s.size();
}

// The file's lines, "\r\n" or "\n" ended, with their numbers; blank lines skipped.
struct Lines {
  std::string_view text;
  int number = 0;
  bool next(std::string_view& line) {
    while (!text.empty()) {
      const std::size_t nl = text.find('\n');
      line = text.substr(0, nl);
      text = nl == std::string_view::npos ? std::string_view{} : text.substr(nl + 1);
      ++number;
      if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
      if (line.find_first_not_of(" \t") != std::string_view::npos) return true;
    }
    return false;
  }
};

}  // namespace

double TrcData::metres_per_unit() const { return units == "mm" ? 0.001 : units == "cm" ? 0.01 : 1.0; }

TrcData parse_trc(std::string_view text, const std::filesystem::path& name) {
  Lines lines{text};
  std::string_view line;
  const auto header_line = [&](const char* what) {
    if (!lines.next(line)) fail_at(name, lines.number, fmt::format("ends before the {} header line (not a TRC file)", what));
    return split_tabs(line);
  };
  if (trim(header_line("PathFileType").front()) != "PathFileType")
    fail_at(name, lines.number, "does not start with PathFileType (not a TRC file)");
  const auto keys = header_line("DataRate ... keys");
  const int keys_line = lines.number;
  const auto values = header_line("DataRate ... values");
  std::map<std::string, std::string, std::less<>> header;
  for (std::size_t i = 0; i < keys.size() && i < values.size(); ++i) header[std::string(trim(keys[i]))] = trim(values[i]);
  for (const char* key : {"DataRate", "NumFrames", "NumMarkers", "Units"})
    if (!header.count(key)) fail_at(name, keys_line, fmt::format("no {} in the header (not a TRC file)", key));
  TrcData data;
  int frame_count = 0, marker_count = 0;
  if (!to_double(header["DataRate"], data.rate) || !(data.rate > 0))
    fail_at(name, lines.number, fmt::format("DataRate '{}' is not a positive number", header["DataRate"]));
  if (!to_int(header["NumFrames"], frame_count) || frame_count < 0)
    fail_at(name, lines.number, fmt::format("NumFrames '{}' is not a count", header["NumFrames"]));
  if (!to_int(header["NumMarkers"], marker_count) || marker_count < 1)
    fail_at(name, lines.number, fmt::format("NumMarkers '{}' is not a positive count", header["NumMarkers"]));
  // Every row holds every marker's cells, short rows too: the header bounds what is allocated.
  const std::string at = fmt::format("{}:{}:", name.string(), lines.number);
  check_limit(at + " NumFrames", frame_count, kMaxFrames);
  check_limit(at + " NumMarkers", marker_count, kMaxMarkers);
  check_memory(fmt::format("{} {} frames of {} markers", at, frame_count, marker_count),
               static_cast<double>(frame_count) * marker_count * sizeof(glm::dvec3));
  data.units = header["Units"];
  if (data.units != "m" && data.units != "mm" && data.units != "cm")
    fail_at(name, lines.number, fmt::format("Units '{}' is not m, cm or mm", data.units));

  const auto names = header_line("Frame# Time names");
  if (names.size() < 2 || trim(names[0]) != "Frame#")
    fail_at(name, lines.number, "the marker names line does not start with Frame# and Time");
  for (std::size_t i = 2; i < names.size(); ++i)
    if (const auto n = trim(names[i]); !n.empty()) data.markers.emplace_back(n);
  if (static_cast<int>(data.markers.size()) != marker_count)
    fail_at(name, lines.number, fmt::format("{} marker names, NumMarkers says {}", data.markers.size(), marker_count));
  header_line("X1 Y1 Z1");

  const std::size_t columns = 2 + 3 * data.markers.size();
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  while (lines.next(line)) {
    if (static_cast<int>(data.frames.size()) == frame_count)
      fail_at(name, lines.number, fmt::format("more rows than NumFrames says ({})", frame_count));
    const auto fields = split_tabs(line);
    if (fields.size() > columns && !std::all_of(fields.begin() + static_cast<std::ptrdiff_t>(columns), fields.end(),
                                                [](std::string_view f) { return trim(f).empty(); }))
      fail_at(name, lines.number, fmt::format("{} values, {} markers take {}", fields.size(), data.markers.size(), columns));
    int frame = 0;
    double time = 0;
    if (!to_int(fields[0], frame)) fail_at(name, lines.number, fmt::format("Frame# '{}' is not a whole number", fields[0]));
    if (fields.size() < 2 || !to_double(fields[1], time))
      fail_at(name, lines.number, fmt::format("frame {}: Time is not a number", frame));
    if (!data.frames.empty() && frame <= data.frames.back())
      fail_at(name, lines.number, fmt::format("frame {} does not follow frame {}", frame, data.frames.back()));
    std::vector<glm::dvec3> row(data.markers.size(), glm::dvec3(kNaN));
    for (std::size_t m = 0; m < data.markers.size(); ++m)
      for (std::size_t a = 0; a < 3; ++a) {
        const std::size_t c = 2 + 3 * m + a;
        if (c >= fields.size() || trim(fields[c]).empty()) continue;   // not seen in this frame
        double v = 0;
        if (!to_double(fields[c], v) || !(std::abs(v) <= kMaxTrcValue))
          fail_at(name, lines.number,
                  fmt::format("frame {}: marker '{}' {} is '{}', not a number within ±{:g}", frame, data.markers[m],
                              "XYZ"[a], fields[c], kMaxTrcValue));
        row[m][static_cast<int>(a)] = v;
      }
    data.frames.push_back(frame);
    data.times.push_back(time);
    data.positions.push_back(std::move(row));
  }
  if (static_cast<int>(data.frames.size()) != frame_count)
    fail_at(name, lines.number, fmt::format("{} rows, NumFrames says {}", data.frames.size(), frame_count));
  if (data.frames.empty()) fail_at(name, 0, "no frames");
  return data;
}

TrcData read_trc(const std::filesystem::path& path) { return parse_trc(read_text_file(path, text_kind::kTrc), path); }

void write_trc_header(std::ostream& out, const std::filesystem::path& path, std::span<const std::string> markers,
                      double rate, int frame_count, int first_frame) {
  out << "PathFileType\t4\t(X/Y/Z)\t" << path.filename().string() << '\n'
      << "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames\n"
      << fmt::format("{}\t{}\t{}\t{}\tm\t{}\t{}\t{}\n", rate, rate, frame_count, markers.size(), rate, first_frame, frame_count)
      << "Frame#\tTime";
  for (const std::string& m : markers) out << '\t' << m << "\t\t";
  out << "\n\t";
  for (std::size_t m = 1; m <= markers.size(); ++m) out << fmt::format("\tX{}\tY{}\tZ{}", m, m, m);
  out << '\n';
}

void write_trc_row(std::ostream& out, int frame, double time, std::span<const glm::dvec3> positions) {
  out << frame << '\t' << fmt::format("{}", time);
  for (const glm::dvec3& p : positions)
    for (int a = 0; a < 3; ++a) {
      out << '\t';
      if (std::isfinite(p[a])) out << fmt::format("{}", p[a]);
    }
  out << '\n';
}

void write_trc(const std::filesystem::path& path, const TrcData& data) {
  if (data.units != "m") throw Error(fmt::format("{}: TRC written in metres, not {}", path.string(), data.units));
  write_file_atomic(path, [&](std::ostream& out) {
    write_trc_header(out, path, data.markers, data.rate, static_cast<int>(data.frames.size()),
                     data.frames.empty() ? 0 : data.frames.front());
    for (std::size_t k = 0; k < data.frames.size(); ++k) write_trc_row(out, data.frames[k], data.times[k], data.positions[k]);
  });
}

}  // namespace hypotrack
