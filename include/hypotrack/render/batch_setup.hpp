#pragma once
// Host-side preparation shared by every backend, so that all of them ray-cast exactly the same
// float data: per (hypothesis, view, part) the camera → part transform and screen bounds, and
// per (hypothesis, view) the region of interest.
#include <cstdint>
#include <glm/glm.hpp>
#include <vector>

#include "hypotrack/render/renderer.hpp"

namespace hypotrack {

// Mirrored in shaders/ (std430); keep the static_asserts in batch_setup.cpp in step.
struct PrimitiveParams {
  std::uint32_t kind;          // PrimitiveKind
  std::uint32_t l_divisions;
  std::uint32_t theta_divisions;
  std::uint32_t label_base;    // make_label(part, 0)
  float radius0[2];
  float taper;
  float length;
};

// How a view turns pixel (u, v) into a camera-space ray (render/primitive_intersect.hpp
// pixel_ray): x = u·scale_x + offset_x, y = v·scale_y + offset_y, computed in double on the host
// (scale = 1/f, offset = (0.5 − c)/f) and rounded to float.
struct ViewParams {
  float scale_x, offset_x, scale_y, offset_y;
  std::uint32_t orthographic;
  std::int32_t width, height;
  std::uint32_t pad;
};

struct PartInstance {
  float camera_to_part[12];    // row-major 3×4 rigid transform: p_part = M · (p_cam, 1)
  std::int32_t x0, y0, x1, y1; // conservative screen bounds [x0, x1) × [y0, y1), clipped; empty if x1 <= x0
};

// Where a part can cover pixels, tighter than its bounds for a slanted limb: the convex hull of
// its projected bounding box (a cone's: frustum), in pixel coordinates (pixel u's centre at u + 0.5), as up to 8
// vertices in order, padded by repeating the last. A row's span of it (footprint_span) limits
// the pixels a backend tests. Mirrored in shaders/ (4 RGBA32 texels).
struct Footprint {
  float xy[16];   // x0, y0, x1, y1, …
};

// Pixels [x0, x1) of row v whose centres the footprint may cover, with kSpanMargin pixels of
// margin for the float rounding of rays; x1 <= x0 when none. The GLSL footprint_span computes
// the same.
constexpr float kSpanMargin = 0.05f;
void footprint_span(const Footprint& footprint, int v, int& x0, int& x1);

// Host-only: a part's axis-aligned bounds in camera space (for CPU acceleration structures).
struct CameraBox {
  float lo[3], hi[3];
};

struct PreparedBatch {
  int hypotheses = 0, views = 0, parts = 0;
  std::vector<PrimitiveParams> primitives;   // [p]
  std::vector<ViewParams> view_params;       // [v]
  std::vector<PartInstance> instances;       // [(h·V + v)·P + p]
  std::vector<Roi> rois;                     // [h·V + v]: union of the part bounds
  std::vector<Footprint> footprints;         // [(h·V + v)·P + p]
  std::vector<CameraBox> boxes;              // [(h·V + v)·P + p], slightly enlarged
  std::vector<glm::dmat4> joint_world;       // [h·J + j] forward kinematics scratch
  std::vector<glm::dmat4> part_world;        // [h·P + p] part → world scratch, shared by the views

  const PartInstance& instance(int h, int v, int p) const {
    return instances[(static_cast<std::size_t>(h) * views + v) * parts + p];
  }
  const ViewParams& view(int v) const { return view_params[v]; }
};

// The host memory a scores batch takes in every backend, bytes: per (hypothesis, view) item its
// part instances, footprints, boxes and ROI (prepare_batch) and its results (silhouette stats,
// each group's pixels and coefficient), per hypothesis its pose and forward kinematics. Callers
// refuse a batch that cannot fit (check_memory) before allocating it.
double batch_bytes(double hypotheses, int views, int parts, int joints, int channels, int groups);

// Validates the request and fills `out` (storage reused across calls).
void prepare_batch(const BatchRequest& request, PreparedBatch& out);

}  // namespace hypotrack
