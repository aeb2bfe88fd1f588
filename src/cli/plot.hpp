#pragma once
// A small log–log line chart drawn with OpenCV, for `hypotrack bench --plot`.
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

}  // namespace hypotrack::cli
