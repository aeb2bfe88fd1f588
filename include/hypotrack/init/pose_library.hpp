#pragma once
// A library of whole-body poses for init without keypoints (docs/init.md): frames drawn from
// motion-capture files (by default the committed data/mocap/*.bvh), each made independent of
// where the person stands and faces (the pelvis at the origin, the hips' line along +X, so the
// person faces +Z), left–right mirrored too, thinned out so that no two lie closer than a few
// centimetres, and retargeted onto a skeleton's pose space by fitting its HumanEva markers.
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "hypotrack/model/body_model.hpp"
#include "hypotrack/model/pose.hpp"
#include "hypotrack/model/skeleton.hpp"

namespace hypotrack {

struct PoseLibraryOptions {
  int frame_step = 12;             // every this many frames of each motion (10 a second at 120 Hz)
  // A pose joins when its markers (pelvis-aligned, facing +Z, scaled to a common height) lie on
  // average at least this far from those of every pose already in, at a 1.70 m stature.
  double min_distance_m = 0.07;
  bool mirrored = true;            // each pose's left–right mirror image too
  int fit_iterations = 20;         // of the marker fit that retargets each pose
  void validate() const;           // throws Error naming the field
};

struct LibraryPose {
  std::string motion;              // the file's name
  int frame = 0;
  bool mirrored = false;
  std::vector<double> params;      // the pose space's DOF values, facing +Z, the pelvis over the origin
};

// data/mocap/*.bvh under data_dir(), in name order.
std::vector<std::filesystem::path> default_pose_motions();

// The library for `skeleton` (its body and pose space, whose base frame also starts each fit)
// from `motions`, in file then frame order. Deterministic. Throws Error naming a file that cannot
// be read or whose skeleton has no markers.
std::vector<LibraryPose> build_pose_library(const Skeleton& skeleton, const BodyModel& body, const PoseSpace& space,
                                            std::span<const std::filesystem::path> motions,
                                            const PoseLibraryOptions& options = {});

// The mean distance between corresponding markers of two poses (metres): how unlike they are.
double mean_marker_distance(std::span<const glm::dvec3> a, std::span<const glm::dvec3> b);

// The figure at `frame` turned about the vertical through its pelvis marker so that the hips'
// line runs along +X (facing +Z), that marker then moved over the origin (its height kept).
void face_forward(const Skeleton& skeleton, const BodyModel& body, int root, std::span<double> frame);

}  // namespace hypotrack
