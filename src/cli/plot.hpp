#pragma once
// Small line charts drawn with OpenCV: log–log for `hypotrack bench --plot`, linear for series
// over time (`hypotrack eval`).
#include <filesystem>
#include <string>
#include <vector>

namespace hypotrack::cli {

struct PlotSeries {
  std::string label;
  int colour_index = 0;   // picks the line colour
  int style_index = 0;    // picks the marker
  std::vector<std::pair<double, double>> points;  // (x, y), both > 0
};

struct PlotPanel {
  std::string title;
  std::vector<PlotSeries> series;
};

// Panels side by side, shared axes; written atomically as PNG.
void write_loglog_plot(const std::filesystem::path& path, const std::vector<PlotPanel>& panels,
                       const std::string& x_label, const std::string& y_label);

// Linear axes from 0, lines without markers (series of hundreds of points); x and y ≥ 0.
void write_line_plot(const std::filesystem::path& path, const std::vector<PlotPanel>& panels,
                     const std::string& x_label, const std::string& y_label);

}  // namespace hypotrack::cli
