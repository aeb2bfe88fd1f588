#include "hypotrack/track/shape_fit.hpp"

#include <algorithm>
#include <chrono>
#include <fmt/format.h>
#include <numeric>
#include <string>

#include "hypotrack/util/error.hpp"

namespace hypotrack {

void ShapeFitOptions::validate() const {
  if (sweeps < 1) throw Error(fmt::format("fit-shape: sweeps {} must be at least 1", sweeps));
  if (!(step > 0.0 && step < 1.0)) throw Error(fmt::format("fit-shape: step {} must be in (0, 1)", step));
  if (!(min_scale > 0.0 && min_scale <= 1.0)) throw Error(fmt::format("fit-shape: min_scale {} must be in (0, 1]", min_scale));
  if (!(max_scale >= 1.0)) throw Error(fmt::format("fit-shape: max_scale {} must be at least 1", max_scale));
  if (!(tolerance >= 0.0)) throw Error(fmt::format("fit-shape: tolerance {} must be >= 0", tolerance));
}

nlohmann::json ShapeFitSummary::to_json(const BodyModel& body) const {
  nlohmann::json scales = nlohmann::json::object();
  for (std::size_t p = 0; p < radius_scale.size() && p < body.parts.size(); ++p)
    scales[body.parts[p].name] = {radius_scale[p].x, radius_scale[p].y};
  return {{"radius_scale", scales}, {"iou_before", iou_before}, {"iou_after", iou_after}, {"renders", renders}, {"ms", ms}};
}

double soft_iou(const SilhouetteStats& s, double image_fg) {
  const double union_ = image_fg + static_cast<double>(s.bg_sum);
  return union_ > 0.0 ? static_cast<double>(s.fg_sum) / union_ : 0.0;
}

BodyModel scaled_body(const BodyModel& body, std::span<const glm::dvec2> radius_scale) {
  if (radius_scale.size() != body.parts.size())
    throw Error(fmt::format("fit-shape: {} radius scales for a body of {} parts", radius_scale.size(), body.parts.size()));
  BodyModel out = body;
  for (std::size_t p = 0; p < out.parts.size(); ++p) out.parts[p].primitive.radius0 *= radius_scale[p];
  return out;
}

ShapeFitSummary fit_shape(Renderer& renderer, const Skeleton& skeleton, const BodyModel& body, std::span<const double> pose,
                          std::span<const Camera> views, std::span<const ViewObservation> observations,
                          const ShapeFitOptions& options) {
  options.validate();
  const auto start = std::chrono::steady_clock::now();
  std::vector<double> image_fg;
  for (const ViewObservation& obs : observations)
    image_fg.push_back(std::accumulate(obs.foreground.begin(), obs.foreground.end(), 0.0));

  ShapeFitSummary summary;
  summary.radius_scale.assign(body.parts.size(), glm::dvec2(1.0));
  BatchResult result;
  const auto mean_iou = [&](std::span<const glm::dvec2> scales) {
    const BodyModel trial = scaled_body(body, scales);
    BatchRequest request = label_request(skeleton, trial, pose, views);
    request.observations = observations;
    request.outputs.labels = false;   // the silhouette statistics are all the fit needs
    renderer.render(request, result);
    ++summary.renders;
    double sum = 0.0;
    for (std::size_t v = 0; v < views.size(); ++v) sum += soft_iou(result.silhouettes[result.index(0, static_cast<int>(v))], image_fg[v]);
    return sum / static_cast<double>(views.size());
  };

  // A left part and its right twin share their scales: people are near symmetric, and one
  // frame's silhouettes rarely show both sides equally well.
  std::vector<std::vector<std::size_t>> units;
  for (std::size_t p = 0; p < body.parts.size(); ++p) {
    const std::string& name = body.parts[p].name;
    if (name.rfind("right_", 0) == 0) continue;
    units.push_back({p});
    if (name.rfind("left_", 0) == 0) {
      const int twin = body.find("right_" + name.substr(5));
      if (twin >= 0) units.back().push_back(static_cast<std::size_t>(twin));
    }
  }
  for (std::size_t p = 0; p < body.parts.size(); ++p)   // a right part without a left twin
    if (body.parts[p].name.rfind("right_", 0) == 0 && body.find("left_" + body.parts[p].name.substr(6)) < 0) units.push_back({p});

  double best = summary.iou_before = mean_iou(summary.radius_scale);
  double step = options.step;
  for (int sweep = 0; sweep < options.sweeps; ++sweep, step *= 0.5) {
    for (const auto& unit : units)
      for (int axis = 0; axis < 2; ++axis) {
        // Up first, then down: the better of the two is kept if it gains.
        const double now = summary.radius_scale[unit[0]][axis];
        const double up = std::clamp(now * (1.0 + step), options.min_scale, options.max_scale);
        const double down = std::clamp(now * (1.0 - step), options.min_scale, options.max_scale);
        std::vector<glm::dvec2> pick;
        for (double value : {up, down}) {
          if (value == now) continue;
          std::vector<glm::dvec2> trial = summary.radius_scale;
          for (std::size_t p : unit) trial[p][axis] = value;
          const double iou = mean_iou(trial);
          if (iou > best + options.tolerance) {
            best = iou;
            pick = std::move(trial);
          }
        }
        if (!pick.empty()) summary.radius_scale = std::move(pick);
      }
  }
  summary.iou_after = best;
  summary.ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  return summary;
}

}  // namespace hypotrack
