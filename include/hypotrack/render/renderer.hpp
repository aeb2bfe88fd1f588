#pragma once
// The batched renderer interface shared by every backend (docs/rendering.md is the contract).
// A request poses the body by N hypotheses, renders each in V calibrated views inside its
// region of interest, and reduces labels against the views' observations.
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "hypotrack/model/body_model.hpp"
#include "hypotrack/model/camera.hpp"
#include "hypotrack/model/skeleton.hpp"
#include "hypotrack/observe/colour_feature.hpp"
#include "hypotrack/observe/view_observation.hpp"
#include "hypotrack/render/device_faults.hpp"

namespace hypotrack {

constexpr std::uint16_t kNoGroup = 0xFFFF;

// Pixel rectangle [x0, x1) × [y0, y1).
struct Roi {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  int width() const { return x1 > x0 ? x1 - x0 : 0; }
  int height() const { return y1 > y0 ? y1 - y0 : 0; }
  bool empty() const { return width() == 0 || height() == 0; }
  std::size_t area() const { return static_cast<std::size_t>(width()) * static_cast<std::size_t>(height()); }
  bool operator==(const Roi&) const = default;
};

// The split/merge grouping: dense atomic region index (BodyModel::dense_region) → group.
struct RegionGroups {
  std::vector<std::uint16_t> group_of;  // kNoGroup: region belongs to no group
  int group_count = 0;
};
// The default grouping: every part is one group.
RegionGroups groups_per_part(const BodyModel& body);

struct RenderOutputs {
  bool histograms = false;   // per-group integer histograms
  bool labels = false;       // full-frame label buffer per (hypothesis, view)
  bool depth = false;        // full-frame depth buffer per (hypothesis, view)
};

struct BatchRequest {
  const Skeleton* skeleton = nullptr;
  const BodyModel* body = nullptr;
  int hypotheses = 0;
  std::span<const double> poses;                  // hypotheses × skeleton->channel_count channel values
  std::span<const Camera> views;                  // V views
  std::span<const ViewObservation> observations;  // V observations, or empty: geometry only
  const RegionGroups* groups = nullptr;           // null: groups_per_part(*body)
  std::span<const float> reference;               // empty, or group_count × kColourBins histograms, each summing to 1
  RenderOutputs outputs;
};

// One pose's label images over `views`, geometry only: the request behind every single-pose
// label render. Holds pointers to its arguments.
inline BatchRequest label_request(const Skeleton& skeleton, const BodyModel& body, std::span<const double> pose,
                                  std::span<const Camera> views) {
  BatchRequest request;
  request.skeleton = &skeleton;
  request.body = &body;
  request.hypotheses = 1;
  request.poses = pose;
  request.views = views;
  request.outputs.labels = true;
  return request;
}

// Silhouette statistics of one (hypothesis, view); foreground values in 1/255 units, integer
// so that every backend and thread count gives the same sums.
struct SilhouetteStats {
  std::uint32_t model_pixels = 0;    // |V|
  std::uint32_t outline_pixels = 0;  // model pixels with a 4-neighbour that is background or off-image
  std::uint64_t fg_sum = 0;          // Σ_V fg
  std::uint64_t bg_sum = 0;          // Σ_V (255 − fg)
  std::uint64_t edge_sum = 0;        // Σ over outline pixels of edge_distance
  bool operator==(const SilhouetteStats&) const = default;
};

struct StageTimes {
  double upload_ms = 0, render_ms = 0, reduce_ms = 0, download_ms = 0;
};

// Reused across calls: backends resize, never shrink, so a steady loop does not allocate.
struct BatchResult {
  std::string backend;   // "embree", "vulkan", "naive"
  std::string device;    // what ran it
  int hypotheses = 0, views = 0, groups = 0;
  std::vector<Roi> rois;                      // [h·V + v]
  std::vector<SilhouetteStats> silhouettes;   // [h·V + v]
  std::vector<std::uint32_t> group_pixels;    // [(h·V + v)·G + g]
  std::vector<float> bhattacharyya;           // [(h·V + v)·G + g]; 0 without reference or pixels
  std::vector<std::uint32_t> histograms;      // [((h·V + v)·G + g)·kColourBins + bin], if asked
  std::vector<std::size_t> image_offsets;     // [h·V + v] start of that image in labels/depth
  std::vector<std::uint32_t> labels;          // full-frame label images, if asked
  std::vector<float> depth;                   // full-frame camera-space z, 0 = background, if asked
  StageTimes stages;
  int layered_items = 0;   // items traced over a shared layer of other items' parts (Embree)

  std::size_t index(int h, int v) const { return static_cast<std::size_t>(h) * views + v; }
};

class Renderer {
public:
  virtual ~Renderer() = default;
  virtual std::string_view backend() const = 0;
  virtual std::string device() const = 0;
  // Throws Error on a bad request (validate_request); fills `result` completely.
  virtual void render(const BatchRequest& request, BatchResult& result) = 0;
  // Every warning and error the Vulkan validation layer reported (RendererOptions::validation)
  // on the devices this renderer used; empty for the CPU backends. Tests fail on any.
  virtual std::vector<std::string> validation_messages() const { return {}; }
};

struct RendererOptions {
  std::string backend = "auto";   // "auto" (Vulkan, else Embree), "vulkan", "embree", "naive"
  std::string device;             // Vulkan device name substring or index; empty = best
  bool validation = false;        // Vulkan validation layer (tests turn it on)
  int threads = 0;                // CPU backends: 0 = all cores
  DeviceFaults faults;            // Vulkan faults to simulate (tests)
};

std::unique_ptr<Renderer> make_renderer(const RendererOptions& options);

// Throws Error with a clear reason: null body/skeleton, empty batch, wrong pose count, NaN in a
// pose, no views, observation size ≠ camera size, group table size mismatch, reference size.
void validate_request(const BatchRequest& request);

}  // namespace hypotrack
