#pragma once
// The degrees of freedom the optimisers move, with their limits, Roberts' sampling steps and the
// hierarchical sampling order. The search layer knows nothing else of the body or the renderer.
#include <span>
#include <string>
#include <vector>

#include "hypotrack/model/body_model.hpp"
#include "hypotrack/model/pose.hpp"
#include "hypotrack/model/skeleton.hpp"

namespace hypotrack {

struct SearchSpace {
  int dims = 0;
  std::vector<std::string> names;        // one per DOF (the PoseSpace's DOF names)
  std::vector<double> lower, upper;      // limits, channel units
  // Roberts' unit of motion per DOF: half a limb width of motion at the end of the limb the DOF
  // moves (translations in channel units, rotations in degrees = atan(half width / limb length)).
  std::vector<double> step;
  // Hierarchical sampling order down the kinematic tree: each level a list of DOF indices,
  // every DOF in exactly one level (root translation, root orientation, then each joint).
  std::vector<std::vector<int>> levels;
  // Which DOFs are angles (degrees; none when empty): a move past a limit is wrapped by 360
  // into the limits where that lands inside them, and clamped only where it does not.
  std::vector<bool> angular;

  // Throws Error naming the field: sizes, lower ≤ upper, steps > 0 and finite, levels a partition.
  void validate() const;
  // Wraps (angles) and clamps every value into [lower, upper] (`x` holds whole vectors back to back).
  void clamp(std::span<double> x) const;
  double clamped(std::size_t dof, double value) const;
  bool inside(std::span<const double> x) const;
};

// The limb a DOF moves: half its width is the smaller semi-axis of the primitive's middle cross
// section (cones: radius0 · (1 + taper) / 2; ellipsoids and boxes: radius0), its length the
// primitive's. Exposed for tests and docs.
struct LimbExtent {
  int part = -1;             // body part index
  double half_width = 0.0;   // metres
  double length = 0.0;       // metres
};
// The limb a joint's DOFs move: the longest part carried by the joint or by its descendants
// down to (not including) the next joints that `space` drives (for the root: the torso).
LimbExtent limb_extent(const PoseSpace& space, const Skeleton& skeleton, const BodyModel& body, int joint);

// Built from a pose space (roberts22_pose_space(body, base) for Roberts' 22 DOFs) and the body's
// primitives. Throws Error for a DOF whose joint carries no part below it.
SearchSpace roberts_search_space(const PoseSpace& space, const Skeleton& skeleton, const BodyModel& body);

}  // namespace hypotrack
