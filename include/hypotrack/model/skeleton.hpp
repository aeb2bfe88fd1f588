#pragma once
// The articulated skeleton as read from motion capture (BVH semantics), and forward kinematics.
#include <glm/glm.hpp>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace hypotrack {

enum class Channel : unsigned char { Xposition, Yposition, Zposition, Xrotation, Yrotation, Zrotation };

std::string_view channel_name(Channel c);                 // "Xrotation", ...
std::optional<Channel> parse_channel(std::string_view s); // nullopt for an unknown name
constexpr bool is_rotation(Channel c) { return c >= Channel::Xrotation; }

struct Joint {
  std::string name;
  int parent = -1;                     // index into Skeleton::joints; -1 for the root
  glm::dvec3 offset{0.0};              // OFFSET, in file units and axes
  std::vector<Channel> channels;       // in file order; rotations compose in this order, degrees
  int first_channel = 0;               // index of channels[0] within one motion frame
  std::optional<glm::dvec3> end_site;  // End Site OFFSET, when the joint has one
};

// How file coordinates map to hypotrack's world: metres, right-handed, Y up.
// world = rotation · (scale · file) for positions; rotations are conjugated by `rotation`.
struct UnitFrame {
  double scale = 1.0;          // file units → metres
  glm::dmat3 rotation{1.0};    // file axes → Y-up axes (identity for Y-up files)
};

struct Skeleton {
  std::vector<Joint> joints;   // file order: every parent precedes its children
  int channel_count = 0;       // values per motion frame
  UnitFrame units;             // detected on import (see detect_unit_frame), overridable
  // The automatic body mapping (auto_mapping.hpp) derived on import from the file's skeleton and
  // motion when no built-in mapping fits and the skeleton is humanoid; else empty. Kept here so
  // that every command reading the file gets the same body even from one frame of its motion.
  std::string auto_mapping;

  int find(std::string_view name) const;   // joint index, or -1
  std::vector<int> children(int joint) const;
  // True when the joint's channels include a position channel (its translation is animated).
  bool has_position_channels(int joint) const;
};

// Guesses the unit scale and up axis of a skeleton (the rule is in docs/bvh.md): the up axis is
// the signed file axis nearest to the direction the leg bones point against, the scale makes the
// stature about 1.7 m, snapped to a common unit factor when one is close. This overload looks at
// the rest pose (zero rotations, OFFSETs).
UnitFrame detect_unit_frame(const Skeleton& skeleton);
// The same over posed frames (`frames` holds whole frames back to back, as Motion::values):
// needed for skeletons whose rest pose is not a standing figure (CC_Base bones all lie along +Y
// at zero rotation). An empty span falls back to the rest pose.
UnitFrame detect_unit_frame(const Skeleton& skeleton, std::span<const double> frames);

// The figure's height in file units: over the posed frames (up to 240 of them, evenly spaced; the
// rest pose when `frames` is empty), the median of the extent of joints and End Sites along the
// axis that `to_y_up` maps onto +Y. Used by detect_unit_frame, reported by `bvh info`.
double figure_stature(const Skeleton& skeleton, std::span<const double> frames, const glm::dmat3& to_y_up);

// The common unit factors detect_unit_frame snaps to (metres per file unit).
inline constexpr double kUnitMetre = 1.0, kUnitCentimetre = 0.01, kUnitMillimetre = 0.001, kUnitInch = 0.0254,
                        kUnitFoot = 0.3048, kUnitCmuCgspeed = 0.056444;

// The rotation taking the signed file axis `up` (0 = X, 1 = Y, 2 = Z; `negative` for -X...) onto +Y:
// a fixed proper rotation, the identity for +Y.
glm::dmat3 up_axis_rotation(int up, bool negative = false);
// Which signed file axis a UnitFrame maps onto +Y, as "y", "z", "-x", ...
std::string up_axis_name(const UnitFrame& units);

// The rest-pose frame: rotations 0, position channels set to the joint's OFFSET.
std::vector<double> rest_frame(const Skeleton& skeleton);

// Joint transform relative to its parent for one frame of channel values: translation by the
// position channels where present (else OFFSET), then the rotation channels in listed order.
glm::dmat4 local_transform(const Joint& joint, std::span<const double> frame);

// World transforms of every joint in file units and axes (`world.size() == joints.size()`).
void forward_kinematics(const Skeleton& skeleton, std::span<const double> frame, std::span<glm::dmat4> world);

// The same in hypotrack's world (metres, Y up): rigid transforms, the unit scale applied to
// translations only.
void forward_kinematics_metric(const Skeleton& skeleton, std::span<const double> frame,
                               std::span<glm::dmat4> world);

}  // namespace hypotrack
