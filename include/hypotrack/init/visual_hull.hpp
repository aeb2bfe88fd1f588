#pragma once
// Where the person stands and how tall they are from their foregrounds alone, for init without
// keypoints (docs/init.md): the visual hull of several calibrated views, carved on a voxel grid
// above the floor, or with one view the largest foreground blob standing on the floor.
// The world is Y up with the floor at y = 0 (docs/conventions.md).
#include <glm/glm.hpp>
#include <span>
#include <string>

#include "hypotrack/model/camera.hpp"
#include "hypotrack/observe/view_observation.hpp"

namespace hypotrack {

struct VisualHullOptions {
  double voxel_m = 0.02;           // the fine grid's voxel side
  // The first pass carves the whole volume the cameras see at this side (larger where that
  // volume would hold more than kMaxCoarseVoxels), keeping a voxel where its footprint holds any
  // foreground; the fine grid then covers the largest connected part of what it kept.
  double coarse_voxel_m = 0.08;
  static constexpr double kMaxCoarseVoxels = 4e6;
  // The fine grid's side grows where its box would hold more than this (foreground everywhere).
  static constexpr double kMaxFineVoxels = 16e6;
  double max_height_m = 2.5;       // the volume: from just below the floor to this height
  double max_depth_m = 15.0;       // and to this far in front of each camera
  int foreground = 128;            // p_f × 255 from which a pixel is the person's
  void validate() const;           // throws Error naming the field
};

struct VisualHull {
  // Of the person: the fine voxels kept within a coarse voxel of the coarse grid's largest
  // connected part (through faces, edges or corners).
  int voxels = 0;
  double voxel_m = 0.0;            // the fine grid's side (VisualHullOptions::voxel_m, or larger)
  glm::dvec3 centroid{0.0};        // of those voxels' centres
  glm::dvec3 location{0.0};        // the floor point below the centroid
  double bottom_m = 0.0, top_m = 0.0;   // the lowest and highest voxel faces, above the floor
  glm::dvec2 axis{1.0, 0.0};       // the principal horizontal axis (x, z): unit, the larger spread
  double major_m = 0.0, minor_m = 0.0;  // the standard deviations along it and across it
  double height_m() const { return top_m - bottom_m; }
};

// The hull of the views' foregrounds (ViewObservation::foreground at each camera's size, the
// cameras undistorted: the observers' working cameras). A voxel is kept when it projects into
// the foreground in every view that sees it (in front of the camera and inside its image), one
// view excepted where three or more see it (a limb one view misses), and two of those views look
// at it from directions 30° to 150° apart (cameras facing each other leave a phantom along the
// line between them). voxels = 0 when nothing is kept. Throws Error for mismatched cameras and views.
VisualHull carve_visual_hull(std::span<const Camera> cameras, std::span<const ViewObservation> views,
                             const VisualHullOptions& options = {});

// One view's largest foreground blob (after a 3×3 opening), its bounding box in pixels; pixels 0
// when there is none.
struct ForegroundBlob {
  int pixels = 0;
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;   // [x0, x1) × [y0, y1)
};
ForegroundBlob largest_foreground_blob(const ViewObservation& view, int foreground = VisualHullOptions{}.foreground);

// A blob seen by one camera standing on the floor: the floor point where the ray through the
// blob's bottom centre meets y = 0 and the height above that point where the ray through its top
// centre passes (on_floor false, nothing measured, when the bottom ray does not meet the floor in
// front of the camera).
struct BlobOnFloor {
  bool on_floor = false;
  glm::dvec3 location{0.0};
  double top_m = 0.0;
};
BlobOnFloor blob_on_floor(const Camera& camera, const ForegroundBlob& blob);

// The cameras that show no foreground at all ("camera 1 ('cam1'), camera 3 ('cam3')"), for
// errors; empty when every one does.
std::string views_without_foreground(std::span<const Camera> cameras, std::span<const ViewObservation> views,
                                     int foreground = VisualHullOptions{}.foreground);

}  // namespace hypotrack
