#pragma once
// The automatic body mapping: for a humanoid BVH skeleton no built-in mapping fits, the joints of
// the pelvis, spine, head, legs and arms found from the skeleton's topology, joint names and
// geometry, written as a mapping text in the form of data/body/*.yaml (docs/body_model.md).
#include <array>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "hypotrack/model/skeleton.hpp"

namespace hypotrack {

// The family name of automatic mappings (BodyModel::family, detect_skeleton_family).
inline constexpr std::string_view kAutoFamily = "auto";

struct HumanoidLeg {
  int thigh = -1, knee = -1, ankle = -1;
  int toe = -1;   // the joint the foot points at; -1: none (its End Site, else on along the shin)
};
struct HumanoidArm {
  int clavicle = -1;   // the joint between the spine and the upper arm, -1 when there is none
  int upper = -1, fore = -1, hand = -1;
  int hand_to = -1;    // the joint the hand points at; -1: none (its End Site, else on along the forearm)
};

// Joint indices of a humanoid skeleton; sides are the subject's own (left = legs[0], arms[0]).
struct Humanoid {
  int pelvis = -1;        // where the leg chains and the spine meet (not always the BVH root)
  int motion = -1;        // the joint at or above the pelvis whose channels carry the global
                          // translation and orientation; -1 when none has 3 position and 3 rotation channels
  std::vector<int> spine; // pelvis … head, in order
  int torso = -1;         // the spine joint after the pelvis
  int neck = -1, head = -1;
  std::array<HumanoidLeg, 2> legs;
  std::array<HumanoidArm, 2> arms;
};

// Finds the humanoid joints. `frames` holds whole frames back to back (Motion::values): the
// first is the reference frame for geometry (which side is left, where forward is), all of them
// choose the motion joint; empty means the rest pose. Throws Error, one line naming what is
// missing, when there is no humanoid structure.
Humanoid find_humanoid(const Skeleton& skeleton, std::span<const double> frames);

// The automatic mapping text (family "auto") from find_humanoid, sizes scaled to the skeleton,
// hinge axes and limits fitted to `frames` (the rule is in docs/body_model.md). Parses with
// parse_body_mapping; throws as find_humanoid does.
std::string auto_body_mapping(const Skeleton& skeleton, std::span<const double> frames);

// What a file's reader keeps in Skeleton::auto_mapping: the automatic mapping when no built-in
// mapping fits the skeleton and it is humanoid, else "".
std::string imported_auto_mapping(const Skeleton& skeleton, std::span<const double> frames);

}  // namespace hypotrack
