#pragma once
// TRC marker trajectories, as OpenSim reads them and Pose2Sim writes them: five tab-separated
// header lines (PathFileType 4 (X/Y/Z) NAME; DataRate CameraRate NumFrames NumMarkers Units
// OrigDataRate OrigDataStartFrame OrigNumFrames and their values; Frame# Time and the marker
// names, each over three columns; X1 Y1 Z1 ...), then a row per frame: Frame#, Time, x y z of
// each marker. An empty cell is a marker not seen in that frame.
#include <filesystem>
#include <glm/glm.hpp>
#include <ostream>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace hypotrack {

struct TrcData {
  std::vector<std::string> markers;
  double rate = 0;                               // DataRate, rows per second
  std::string units = "m";                       // "m", "cm" or "mm": the positions' unit, as in the file
  std::vector<int> frames;                       // Frame#, increasing
  std::vector<double> times;                     // Time, seconds
  std::vector<std::vector<glm::dvec3>> positions;   // [row][marker]; NaN coordinates: an empty cell

  // Metres per unit of `units`.
  double metres_per_unit() const;
};

// Throws Error("<file>:<line>: ...") on anything but a TRC as above: a header line missing or
// wrong, a NumMarkers other than the names given, a unit not m, cm or mm, a row of too many
// values or one that is not a number, rows other than NumFrames, frames that do not increase.
TrcData read_trc(const std::filesystem::path& path);
TrcData parse_trc(std::string_view text, const std::filesystem::path& name_for_errors);

// Written atomically, in metres (data.units must be "m"), Pose2Sim's header.
void write_trc(const std::filesystem::path& path, const TrcData& data);

// The pieces write_trc writes, for a writer that streams its rows: the five header lines (the
// file's name in the first), and one row (a NaN coordinate makes an empty cell).
void write_trc_header(std::ostream& out, const std::filesystem::path& path, std::span<const std::string> markers,
                      double rate, int frame_count, int first_frame);
void write_trc_row(std::ostream& out, int frame, double time, std::span<const glm::dvec3> positions);

}  // namespace hypotrack
