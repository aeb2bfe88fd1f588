#pragma once
// Pose spaces: named degrees of freedom with limits over a skeleton's channel vector.
#include <array>
#include <glm/glm.hpp>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "hypotrack/model/skeleton.hpp"

namespace hypotrack {

// A hinge (Roberts' one-DOF elbow and knee): the parameter, in degrees, is a rotation about a
// fixed axis of the joint's own frame, written into all three of the joint's rotation channels.
// Reading a frame back takes the twist of the joint's rotation about that axis, so a frame whose
// joint rotation is a pure hinge (the CMU elbows and knees are) round-trips exactly.
struct Hinge {
  glm::dvec3 axis{1.0, 0.0, 0.0};   // unit, in the joint's file axes
  std::array<int, 3> channels{};    // frame indices of the joint's rotation channels, in listed order
  std::array<int, 3> axes{};        // the axis of each of those channels: 0 = X, 1 = Y, 2 = Z
};

struct Dof {
  std::string name;       // "<joint>.<channel>", e.g. "LeftKnee.Xrotation"; "<joint>.hinge" for a hinge
  int channel = -1;       // index into a motion frame; -1 for a hinge
  double lower = -1e30;   // limits, in channel units (degrees or file units)
  double upper = 1e30;
  std::optional<Hinge> hinge;
  bool angular = false;   // a rotation channel or a hinge: degrees, the same pose every 360
};

// `degrees` moved by the multiple of 360 that brings it into [lower, upper], when one does
// (179.69 into [-240, -120] is -180.31); else unchanged, for the caller to clamp or refuse.
// An angle is always wrapped before it is compared with its limits.
double wrap_into_limits(double degrees, double lower, double upper);

// Where the root's rotations turn the body. By default (no pivot) the root's translation DOFs
// are its position channels, so a rotation swings the torso about the pelvis and a tilt about
// the chest needs a coupled translation; with a pivot they place a point of the torso instead
// (root position = value − R_root · offset), so that tilt is one DOF.
struct RootPivot {
  glm::dvec3 offset{0.0};                   // the pivot in the root's own frame, file units and axes
  std::array<int, 3> position{};            // frame indices of the root's X, Y, Z position channels
  std::vector<std::array<int, 2>> rotation; // the root's rotation channels: {frame index, axis}, listed order
};

// A pose space maps a parameter vector onto a full frame of channel values: channels not
// driven by a DOF keep the value of `base` (a reference frame).
struct PoseSpace {
  std::vector<Dof> dofs;
  std::vector<double> base;   // skeleton.channel_count values
  std::optional<RootPivot> pivot;   // none: the root's position channels are the DOFs (BVH semantics)

  int size() const { return static_cast<int>(dofs.size()); }
  void to_frame(std::span<const double> params, std::span<double> frame) const;
  // Angular DOFs come wrapped into their limits (wrap_into_limits).
  void from_frame(std::span<const double> frame, std::span<double> params) const;
  // Roberts' quadratic ramp: Σ over DOFs of (distance outside [lower, upper])², 0 inside.
  double limit_penalty(std::span<const double> params) const;
};

// The joint whose position channels `space`'s translation DOFs drive: the BVH root for the
// built-in families, the joint below a static root that carries the motion for others (Bandai's
// Hips below joint_Root); the BVH root when no DOF drives a position channel. Roberts' root
// translation and torso orientation are this joint's channels; its parent must keep still for
// the translation DOFs to be positions in the world (they are in the parent's frame).
int root_joint(const PoseSpace& space, const Skeleton& skeleton);

// `frame` (channel values) with the whole figure moved by `motion`, a rigid transform of the
// world (metres, Y up) applied to joint `root`'s world transform: its rotation and position
// channels are rewritten (the parents above it keep still). Throws Error unless the joint has
// three position channels and three rotation channels about distinct axes.
void move_figure(const Skeleton& skeleton, int root, const glm::dmat4& motion, std::span<double> frame);

// Turns `space`'s root rotations (those of root_joint) about the point at `fraction` of the
// part's axis (0: its origin, 1: its far end), placed in the root's frame at `frame` (channel
// values). Throws Error when the root has no position channels or the part index is bad.
struct BodyModel;
void set_root_pivot(PoseSpace& space, const Skeleton& skeleton, const BodyModel& body, int part, double fraction,
                    std::span<const double> frame);

// Every channel of the skeleton as a DOF (rotation limits ±180°, translations unbounded).
PoseSpace full_pose_space(const Skeleton& skeleton, std::span<const double> base);
// Roberts §3.1: 3 root translations and 19 rotations (3 torso, 4 per limb: 3 at the shoulder
// or hip, 1 hinge at the elbow or knee); other channels fixed at base. Roberts' torso is the
// root of the tree, so its rotations are the root joint's (the global orientation). The DOFs and
// limits come from the skeleton's default mapping, built-in or automatic (docs/body_model.md).
PoseSpace roberts22_pose_space(const Skeleton& skeleton, std::span<const double> base);
// The same from a body model's own mapping (BodyModel::roberts22); throws Error when it has none.
struct BodyModel;
PoseSpace roberts22_pose_space(const BodyModel& body, std::span<const double> base);

}  // namespace hypotrack
