#include "hypotrack/track/shape_fit.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <chrono>
#include <fmt/format.h>
#include <glm/gtc/matrix_transform.hpp>
#include <numeric>
#include <string>

#include "hypotrack/util/error.hpp"

namespace hypotrack {

void ShapeFitOptions::validate() const {
  if (sweeps < 1) throw Error(fmt::format("fit-shape: sweeps {} must be at least 1", sweeps));
  if (!(step > 0.0 && step < 1.0)) throw Error(fmt::format("fit-shape: step {} must be in (0, 1)", step));
  if (!(shift_step > 0.0)) throw Error(fmt::format("fit-shape: shift_step {} must be > 0", shift_step));
  if (!(min_scale > 0.0 && min_scale <= 1.0)) throw Error(fmt::format("fit-shape: min_scale {} must be in (0, 1]", min_scale));
  if (!(max_scale >= 1.0)) throw Error(fmt::format("fit-shape: max_scale {} must be at least 1", max_scale));
  if (!(max_shift >= 0.0)) throw Error(fmt::format("fit-shape: max_shift {} must be >= 0", max_shift));
  if (!(tolerance >= 0.0)) throw Error(fmt::format("fit-shape: tolerance {} must be >= 0", tolerance));
}

nlohmann::json ShapeFitSummary::to_json(const BodyModel& body) const {
  nlohmann::json parts = nlohmann::json::object();
  for (std::size_t p = 0; p < shape.size() && p < body.parts.size(); ++p)
    parts[body.parts[p].name] = {{"radius", {shape[p].radius.x, shape[p].radius.y}},
                                 {"length", shape[p].length},
                                 {"shift", {shape[p].shift.x, shape[p].shift.y, shape[p].shift.z}}};
  return {{"shape", parts}, {"iou_before", iou_before}, {"iou_after", iou_after}, {"renders", renders}, {"ms", ms}};
}

std::string shaped_body_mapping(std::string_view mapping_text, const BodyModel& body, std::span<const PartShape> shape) {
  if (shape.size() != body.parts.size())
    throw Error(fmt::format("fit-shape: {} part shapes for a body of {} parts", shape.size(), body.parts.size()));
  YAML::Node root = YAML::Load(std::string(mapping_text));
  for (YAML::Node part : root["parts"]) {
    const int p = body.find(part["name"].as<std::string>());
    if (p < 0) continue;
    const Primitive& primitive = body.parts[static_cast<std::size_t>(p)].primitive;
    const PartShape& s = shape[static_cast<std::size_t>(p)];
    const glm::dvec3 offset = (part["offset"] ? glm::dvec3(part["offset"][0].as<double>(), part["offset"][1].as<double>(),
                                                           part["offset"][2].as<double>())
                                              : glm::dvec3(0.0)) + s.shift;
    // Six significant digits (a micrometre): a Node would keep a double's seventeen.
    const auto number = [](double v) { return YAML::Node(fmt::format("{:.6g}", v)); };
    const auto flow = [&](std::initializer_list<double> values) {
      YAML::Node n;
      for (const double v : values) n.push_back(number(v));
      n.SetStyle(YAML::EmitterStyle::Flow);
      return n;
    };
    part["radius0"] = flow({primitive.radius0.x * s.radius.x, primitive.radius0.y * s.radius.y});
    part["length"] = number(primitive.length * s.length);
    part["offset"] = flow({offset.x, offset.y, offset.z});
    part.SetStyle(YAML::EmitterStyle::Flow);
  }
  YAML::Emitter out;
  out << root;
  return std::string(out.c_str()) + "\n";
}

double soft_iou(const SilhouetteStats& s, double image_fg) {
  const double union_ = image_fg + static_cast<double>(s.bg_sum);
  return union_ > 0.0 ? static_cast<double>(s.fg_sum) / union_ : 0.0;
}

BodyModel shaped_body(const BodyModel& body, std::span<const PartShape> shape) {
  if (shape.size() != body.parts.size())
    throw Error(fmt::format("fit-shape: {} part shapes for a body of {} parts", shape.size(), body.parts.size()));
  BodyModel out = body;
  for (std::size_t p = 0; p < out.parts.size(); ++p) {
    Part& part = out.parts[p];
    part.primitive.radius0 *= shape[p].radius;
    part.primitive.length *= shape[p].length;
    part.offset = part.offset * glm::translate(glm::dmat4(1.0), shape[p].shift);
  }
  return out;
}

namespace {

// One coordinate of the search: a factor (semi-axis, length) or a shift component of one part and its twin.
enum class Coordinate { RadiusX, RadiusY, Length, ShiftAlong, ShiftForward };

double& value(PartShape& s, Coordinate c) {
  switch (c) {
    case Coordinate::RadiusX: return s.radius.x;
    case Coordinate::RadiusY: return s.radius.y;
    case Coordinate::Length: return s.length;
    case Coordinate::ShiftAlong: return s.shift.z;
    case Coordinate::ShiftForward: break;
  }
  return s.shift.y;
}

}  // namespace

ShapeFitSummary fit_shape(Renderer& renderer, const Skeleton& skeleton, const BodyModel& body, std::span<const double> pose,
                          std::span<const Camera> views, std::span<const ViewObservation> observations,
                          const ShapeFitOptions& options) {
  options.validate();
  const auto start = std::chrono::steady_clock::now();
  std::vector<double> image_fg;
  for (const ViewObservation& obs : observations)
    image_fg.push_back(std::accumulate(obs.foreground.begin(), obs.foreground.end(), 0.0));

  ShapeFitSummary summary;
  summary.shape.assign(body.parts.size(), PartShape{});
  BatchResult result;
  const auto mean_iou = [&](std::span<const PartShape> shape) {
    const BodyModel trial = shaped_body(body, shape);
    BatchRequest request = label_request(skeleton, trial, pose, views);
    request.observations = observations;
    request.outputs.labels = false;   // the silhouette statistics are all the fit needs
    renderer.render(request, result);
    ++summary.renders;
    double sum = 0.0;
    for (std::size_t v = 0; v < views.size(); ++v) sum += soft_iou(result.silhouettes[result.index(0, static_cast<int>(v))], image_fg[v]);
    return sum / static_cast<double>(views.size());
  };

  // A left part and its right twin share their shape: people are near symmetric, and one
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
  // Every part moves along its bone; the trunk and head also forward and back (their part
  // frames' y; x is left–right, where the symmetric body has nothing to fit).
  const auto coordinates = [&](std::size_t part) {
    std::vector<Coordinate> c{Coordinate::RadiusX, Coordinate::RadiusY};
    if (!options.lengths) return c;
    c.insert(c.end(), {Coordinate::Length, Coordinate::ShiftAlong});
    const std::string& name = body.parts[part].name;
    if (name == "pelvis" || name == "torso" || name == "head") c.push_back(Coordinate::ShiftForward);
    return c;
  };

  double best = summary.iou_before = mean_iou(summary.shape);
  for (int sweep = 0; sweep < options.sweeps; ++sweep) {
    const double factor = options.step / static_cast<double>(1 << sweep), shift = options.shift_step / static_cast<double>(1 << sweep);
    for (const auto& unit : units)
      for (const Coordinate c : coordinates(unit[0])) {
        // Up first, then down: the better of the two is kept if it gains.
        const bool is_shift = c == Coordinate::ShiftAlong || c == Coordinate::ShiftForward;
        const double now = value(summary.shape[unit[0]], c);
        const double lo = is_shift ? -options.max_shift : options.min_scale, hi = is_shift ? options.max_shift : options.max_scale;
        const double up = std::clamp(is_shift ? now + shift : now * (1.0 + factor), lo, hi);
        const double down = std::clamp(is_shift ? now - shift : now * (1.0 - factor), lo, hi);
        std::vector<PartShape> pick;
        for (double trial_value : {up, down}) {
          if (trial_value == now) continue;
          std::vector<PartShape> trial = summary.shape;
          for (std::size_t p : unit) value(trial[p], c) = trial_value;
          const double iou = mean_iou(trial);
          if (iou > best + options.tolerance) {
            best = iou;
            pick = std::move(trial);
          }
        }
        if (!pick.empty()) summary.shape = std::move(pick);
      }
  }
  summary.iou_after = best;
  summary.ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  return summary;
}

}  // namespace hypotrack
