#include "cli/plot.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <opencv2/imgproc.hpp>

#include "hypotrack/util/atomic_file.hpp"
#include "hypotrack/util/error.hpp"

namespace hypotrack::cli {
namespace {

const cv::Scalar kColours[] = {{200, 90, 30}, {40, 140, 40}, {30, 30, 200}, {160, 60, 160}, {20, 160, 200}};
constexpr int kPanelW = 560, kPanelH = 460, kMarginL = 80, kMarginR = 20, kMarginT = 40, kMarginB = 60;

void draw_marker(cv::Mat& img, cv::Point p, int style, const cv::Scalar& c) {
  switch (style % 3) {
    case 0: cv::circle(img, p, 5, c, cv::FILLED, cv::LINE_AA); break;
    case 1: cv::rectangle(img, p - cv::Point(5, 5), p + cv::Point(5, 5), c, cv::FILLED); break;
    default: {
      const std::vector<cv::Point> tri{p + cv::Point(0, -6), p + cv::Point(6, 5), p + cv::Point(-6, 5)};
      cv::fillConvexPoly(img, tri, c, cv::LINE_AA);
    }
  }
}

// Panel title and x label; the y label on the first panel only (empty elsewhere).
void draw_labels(cv::Mat& img, int ox, int w, int h, const std::string& title, const std::string& x_label,
                 const std::string& y_label) {
  cv::putText(img, title, cv::Point(ox + kMarginL + w / 2 - 30, 25), cv::FONT_HERSHEY_SIMPLEX, 0.6, cv::Scalar(0, 0, 0), 1,
              cv::LINE_AA);
  cv::putText(img, x_label, cv::Point(ox + kMarginL + w / 2 - 40, kMarginT + h + 45), cv::FONT_HERSHEY_SIMPLEX, 0.5,
              cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  if (!y_label.empty())
    cv::putText(img, y_label, cv::Point(5, kMarginT - 10), cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0), 1,
                cv::LINE_AA);
}

}  // namespace

void write_loglog_plot(const std::filesystem::path& path, const std::vector<PlotPanel>& panels,
                       const std::string& x_label, const std::string& y_label) {
  double xmin = 1e300, xmax = 0, ymin = 1e300, ymax = 0;
  for (const auto& panel : panels)
    for (const auto& s : panel.series)
      for (auto [x, y] : s.points) {
        if (!(x > 0) || !(y > 0)) continue;
        xmin = std::min(xmin, x), xmax = std::max(xmax, x), ymin = std::min(ymin, y), ymax = std::max(ymax, y);
      }
  if (panels.empty() || xmax <= 0) throw Error("plot: nothing to draw");
  const double lx0 = std::log10(xmin) - 0.1, lx1 = std::log10(xmax) + 0.1;
  const double ly0 = std::floor(std::log10(ymin)), ly1 = std::ceil(std::log10(ymax) + 1e-9);
  const int legend_h = 22 * static_cast<int>(std::max_element(panels.begin(), panels.end(), [](auto& a, auto& b) {
                                                return a.series.size() < b.series.size();
                                              })->series.size());
  cv::Mat img(kPanelH + legend_h, kPanelW * static_cast<int>(panels.size()), CV_8UC3, cv::Scalar(255, 255, 255));
  for (std::size_t pi = 0; pi < panels.size(); ++pi) {
    const int ox = static_cast<int>(pi) * kPanelW;
    const int w = kPanelW - kMarginL - kMarginR, h = kPanelH - kMarginT - kMarginB;
    auto to_px = [&](double x, double y) {
      return cv::Point(ox + kMarginL + static_cast<int>((std::log10(x) - lx0) / (lx1 - lx0) * w),
                       kMarginT + h - static_cast<int>((std::log10(y) - ly0) / (ly1 - ly0) * h));
    };
    cv::rectangle(img, cv::Point(ox + kMarginL, kMarginT), cv::Point(ox + kMarginL + w, kMarginT + h),
                  cv::Scalar(0, 0, 0));
    for (double e = ly0; e <= ly1 + 1e-9; e += 1) {  // decades on y
      const cv::Point a = to_px(std::pow(10.0, lx0), std::pow(10.0, e));
      cv::line(img, cv::Point(ox + kMarginL, a.y), cv::Point(ox + kMarginL + w, a.y), cv::Scalar(220, 220, 220));
      cv::putText(img, fmt::format("1e{}", static_cast<int>(e)), cv::Point(ox + 20, a.y + 5),
                  cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
    }
    std::vector<double> xs;
    for (const auto& s : panels[pi].series)
      for (auto [x, y] : s.points) xs.push_back(x);
    std::sort(xs.begin(), xs.end());
    xs.erase(std::unique(xs.begin(), xs.end()), xs.end());
    for (double x : xs) {
      const cv::Point a = to_px(x, std::pow(10.0, ly0));
      cv::putText(img, fmt::format("{}", x), cv::Point(a.x - 12, kMarginT + h + 20), cv::FONT_HERSHEY_SIMPLEX, 0.45,
                  cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
    }
    draw_labels(img, ox, w, h, panels[pi].title, x_label, pi == 0 ? y_label : std::string());
    int row = 0;
    for (const auto& s : panels[pi].series) {
      const cv::Scalar colour = kColours[s.colour_index % std::size(kColours)];
      for (std::size_t i = 0; i < s.points.size(); ++i) {
        const cv::Point p = to_px(s.points[i].first, s.points[i].second);
        if (i > 0) cv::line(img, to_px(s.points[i - 1].first, s.points[i - 1].second), p, colour, 2, cv::LINE_AA);
        draw_marker(img, p, s.style_index, colour);
      }
      const cv::Point legend(ox + kMarginL + 10, kPanelH + 16 + 22 * row++);
      draw_marker(img, legend, s.style_index, colour);
      cv::putText(img, s.label, legend + cv::Point(14, 5), cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0), 1,
                  cv::LINE_AA);
    }
  }
  write_image_atomic(path, img);
}

void write_line_plot(const std::filesystem::path& path, const std::vector<PlotPanel>& panels,
                     const std::string& x_label, const std::string& y_label) {
  double xmax = 0, ymax = 0;
  for (const auto& panel : panels)
    for (const auto& s : panel.series)
      for (auto [x, y] : s.points) xmax = std::max(xmax, x), ymax = std::max(ymax, y);
  if (panels.empty() || !(xmax > 0)) throw Error("plot: nothing to draw");
  // Round the y range up to 1, 2 or 5 times a power of ten, in five grid steps.
  const double unit = std::pow(10.0, std::floor(std::log10(ymax > 0 ? ymax : 1.0)));
  double top = unit;
  for (double f : {1.0, 2.0, 5.0, 10.0})
    if (f * unit >= ymax) {
      top = f * unit;
      break;
    }
  std::size_t rows = 0;
  for (const auto& panel : panels) rows = std::max(rows, panel.series.size());
  cv::Mat img(kPanelH + 22 * static_cast<int>(rows), kPanelW * static_cast<int>(panels.size()), CV_8UC3,
              cv::Scalar(255, 255, 255));
  const int w = kPanelW - kMarginL - kMarginR, h = kPanelH - kMarginT - kMarginB;
  for (std::size_t pi = 0; pi < panels.size(); ++pi) {
    const int ox = static_cast<int>(pi) * kPanelW;
    auto to_px = [&](double x, double y) {
      return cv::Point(ox + kMarginL + static_cast<int>(x / xmax * w), kMarginT + h - static_cast<int>(y / top * h));
    };
    cv::rectangle(img, cv::Point(ox + kMarginL, kMarginT), cv::Point(ox + kMarginL + w, kMarginT + h), cv::Scalar(0, 0, 0));
    for (int g = 0; g <= 5; ++g) {
      const cv::Point a = to_px(0, top * g / 5), b = to_px(xmax * g / 5, 0);
      cv::line(img, cv::Point(ox + kMarginL, a.y), cv::Point(ox + kMarginL + w, a.y), cv::Scalar(220, 220, 220));
      cv::putText(img, fmt::format("{:g}", top * g / 5), cv::Point(ox + 20, a.y + 5), cv::FONT_HERSHEY_SIMPLEX, 0.45,
                  cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
      cv::putText(img, fmt::format("{:g}", xmax * g / 5), cv::Point(b.x - 12, kMarginT + h + 20), cv::FONT_HERSHEY_SIMPLEX,
                  0.45, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
    }
    draw_labels(img, ox, w, h, panels[pi].title, x_label, pi == 0 ? y_label : std::string());
    int row = 0;
    for (const auto& s : panels[pi].series) {
      const cv::Scalar colour = kColours[s.colour_index % std::size(kColours)];
      for (std::size_t i = 1; i < s.points.size(); ++i)
        cv::line(img, to_px(s.points[i - 1].first, s.points[i - 1].second), to_px(s.points[i].first, s.points[i].second),
                 colour, 1, cv::LINE_AA);
      const cv::Point legend(ox + kMarginL + 10, kPanelH + 16 + 22 * row++);
      cv::line(img, legend - cv::Point(6, 0), legend + cv::Point(6, 0), colour, 2, cv::LINE_AA);
      cv::putText(img, s.label, legend + cv::Point(14, 5), cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0), 1,
                  cv::LINE_AA);
    }
  }
  write_image_atomic(path, img);
}

}  // namespace hypotrack::cli
