#pragma once
// `track --fit-shape`: the body's primitives fitted to the observed silhouettes at the known first
// pose. The default primitives of data/body/*.yaml are one generic body; a person of another build
// (the synth MakeHuman mesh, a real athlete) then has a likelihood whose peak sits off the true
// pose. Coordinate search over each part's semi-axes, length and placement along its bone (the
// pelvis, torso and head also forward and back), a left part tied to its right twin, maximising
// the mean soft IoU of the model silhouette with the foreground map over all views.
#include <glm/glm.hpp>
#include <nlohmann/json.hpp>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "hypotrack/model/body_model.hpp"
#include "hypotrack/render/renderer.hpp"

namespace hypotrack {

// One part's primitive relative to the mapping's: factors on its semi-axes (radius0.x, radius0.y)
// and its length, and a shift of the primitive in its own part frame (metres).
struct PartShape {
  glm::dvec2 radius{1.0};
  double length = 1.0;
  glm::dvec3 shift{0.0};
  bool operator==(const PartShape&) const = default;
};

struct ShapeFitOptions {
  int sweeps = 4;               // passes over every coordinate
  double step = 0.2;            // the first pass tries each factor × (1 ± step); each later pass halves it
  double shift_step = 0.04;     // the first pass tries each shift ± this (metres); halving too
  double min_scale = 0.5;       // factors stay within [min, max] of the mapping's radii and lengths
  double max_scale = 2.0;
  double max_shift = 0.15;      // metres, each shift component
  bool lengths = true;          // also lengths and shifts (false: the semi-axes only)
  double tolerance = 1e-5;      // a trial must raise the mean IoU by more than this to be taken
  void validate() const;        // throws Error naming the field
};

struct ShapeFitSummary {
  std::vector<PartShape> shape;           // per part
  double iou_before = 0.0, iou_after = 0.0;   // mean soft IoU over the views
  int renders = 0;                        // renderer calls (one body each)
  double ms = 0.0;
  nlohmann::json to_json(const BodyModel& body) const;
};

// Soft IoU of one (hypothesis, view): Σ_V fg / (Σ_I fg + Σ_V (1 − fg)), fg in [0, 1].
double soft_iou(const SilhouetteStats& s, double image_fg);

// The body with each part's primitive reshaped (one PartShape per part).
BodyModel shaped_body(const BodyModel& body, std::span<const PartShape> shape);

// A body mapping's text (docs/body_model.md) with each part's primitive reshaped as `shape` says:
// its semi-axes, length (a number, also where the mapping had `auto`) and origin, from `body`,
// the model the mapping builds. What `init` writes as body.yaml, for `track --body`.
std::string shaped_body_mapping(std::string_view mapping_text, const BodyModel& body, std::span<const PartShape> shape);

// Fits the part shapes of `body` at `pose` (channel values) against the views' foreground maps.
// One renderer call per trial body (a body, unlike a pose, cannot vary inside one batch).
ShapeFitSummary fit_shape(Renderer& renderer, const Skeleton& skeleton, const BodyModel& body, std::span<const double> pose,
                          std::span<const Camera> views, std::span<const ViewObservation> observations,
                          const ShapeFitOptions& options = {});

}  // namespace hypotrack
