#pragma once
// `track --fit-shape`: the body's primitives fitted to the observed silhouettes at the known first
// pose. The default radii of data/body/*.yaml are one generic body; a person of another build
// (the synth MakeHuman mesh, a real athlete) then has a likelihood whose peak sits off the true
// pose. Coordinate search over per-part radius scales (each semi-axis on its own, a left part tied
// to its right twin) maximising the mean soft IoU of the model silhouette with the foreground map
// over all views.
#include <glm/glm.hpp>
#include <nlohmann/json.hpp>
#include <span>
#include <vector>

#include "hypotrack/model/body_model.hpp"
#include "hypotrack/render/renderer.hpp"

namespace hypotrack {

struct ShapeFitOptions {
  int sweeps = 4;               // passes over every (part, semi-axis)
  double step = 0.2;            // the first pass tries each scale × (1 ± step); each later pass halves it
  double min_scale = 0.5;       // scales stay within [min, max] of the mapping's radii
  double max_scale = 2.0;
  double tolerance = 1e-5;      // a trial must raise the mean IoU by more than this to be taken
  void validate() const;        // throws Error naming the field
};

struct ShapeFitSummary {
  std::vector<glm::dvec2> radius_scale;   // per part: factors on radius0.x and radius0.y
  double iou_before = 0.0, iou_after = 0.0;   // mean soft IoU over the views
  int renders = 0;                        // renderer calls (one body each)
  double ms = 0.0;
  nlohmann::json to_json(const BodyModel& body) const;
};

// Soft IoU of one (hypothesis, view): Σ_V fg / (Σ_I fg + Σ_V (1 − fg)), fg in [0, 1].
double soft_iou(const SilhouetteStats& s, double image_fg);

// The body with each part's radius0 multiplied by its scale (one per part).
BodyModel scaled_body(const BodyModel& body, std::span<const glm::dvec2> radius_scale);

// Fits the radius scales of `body` at `pose` (channel values) against the views' foreground maps.
// One renderer call per trial body (a body, unlike a pose, cannot vary inside one batch).
ShapeFitSummary fit_shape(Renderer& renderer, const Skeleton& skeleton, const BodyModel& body, std::span<const double> pose,
                          std::span<const Camera> views, std::span<const ViewObservation> observations,
                          const ShapeFitOptions& options = {});

}  // namespace hypotrack
