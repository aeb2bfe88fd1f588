#pragma once
// The body: analytic primitives fixed to skeleton bones, each surface cut into atomic regions.
#include <cstdint>
#include <filesystem>
#include <glm/glm.hpp>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "hypotrack/model/pose.hpp"
#include "hypotrack/model/skeleton.hpp"

namespace hypotrack {

// Every primitive lives in its part frame: origin at the bone's start joint, +z along the bone
// (the surface coordinate l runs from 0 to length along +z), θ measured around z from +x
// towards +y (Sidenbladh's unwrapped limb surface, cut at +x).
enum class PrimitiveKind : std::uint32_t {
  Cone = 0,       // truncated elliptic cone (a quadric: both semi-axes scale by the same taper),
                  // flat caps at z = 0 and z = length; taper 1 = elliptic cylinder
  Ellipsoid = 1,  // centred at z = length/2, semi-axes (radius0.x, radius0.y, length/2); a sphere when all equal
  Box = 2,        // |x| ≤ radius0.x, |y| ≤ radius0.y, 0 ≤ z ≤ length
};

struct Primitive {
  PrimitiveKind kind = PrimitiveKind::Cone;
  glm::dvec2 radius0{0.05};   // semi-axes (x, y) at z = 0, metres
  double taper = 1.0;         // cones: semi-axes at z = length are taper · radius0
  double length = 0.3;        // metres
};

// Atomic surface regions of one primitive: side cells ordered l-major,
// region = l_index · theta_divisions + theta_index, then (cones and boxes) the cap at z = 0 as
// region l·θ count and the cap at z = length as the one after it.
struct SurfaceGrid {
  int l_divisions = 4;
  int theta_divisions = 8;
};

struct Part {
  std::string name;           // one of the 15 standard part names (see standard_part_names)
  int bone = -1;              // skeleton joint whose (metric) world frame carries the part
  glm::dmat4 offset{1.0};     // rigid part frame relative to that joint's frame
  Primitive primitive;
  SurfaceGrid grid;
};

// A label packs part and region: (part + 1) << 16 | region; 0 is background.
constexpr std::uint32_t kBackgroundLabel = 0;
constexpr std::uint32_t make_label(int part, int region) {
  return (static_cast<std::uint32_t>(part + 1) << 16) | static_cast<std::uint32_t>(region);
}
constexpr int label_part(std::uint32_t label) { return static_cast<int>(label >> 16) - 1; }
constexpr int label_region(std::uint32_t label) { return static_cast<int>(label & 0xFFFFu); }

int region_count(const Part& part);  // side cells plus caps

// Where a HumanEva marker sits: the mean of some joints' world positions or, when `part` is
// set, the point at l · length along that part's +z axis from its origin.
struct MarkerSource {
  std::vector<int> joints;
  int part = -1;
  double l = 1.0;
};

struct BodyModel {
  std::string family;                 // the mapping's family ("cgspeed", ... or a user's own name)
  std::vector<Part> parts;
  std::vector<MarkerSource> markers;  // in humaneva_marker_names() order; empty if the mapping gives none
  std::vector<Dof> roberts22;         // the mapping's 22-DOF pose space (pose.hpp); empty if it gives none

  int find(std::string_view part_name) const;      // part index, or -1
  int atomic_region_count() const;                 // over all parts
  int region_base(int part) const;                 // dense index of (part, 0)
  int dense_region(std::uint32_t label) const;     // label → dense atomic index, -1 for background

  // Metric, Y-up world transform of every part's frame for one frame of channel values.
  void part_transforms(const Skeleton& skeleton, std::span<const double> frame,
                       std::span<glm::dmat4> out) const;
};

// The 15 parts of a complete body, in this order: pelvis, torso, head, left/right upper arm,
// left/right lower arm, left/right hand, left/right upper leg, left/right lower leg, left/right foot.
std::span<const std::string_view> standard_part_names();

// Builds a body model from a skeleton by a mapping file (YAML or JSON, docs/body_model.md); an
// empty path means the built-in mapping of the skeleton's family (below), as every --body
// option defaults. Errors name the file, the line and the key.
BodyModel build_body_model(const Skeleton& skeleton, const std::filesystem::path& mapping_file);
// The same from mapping text; `name_for_errors` stands for the file in messages.
BodyModel parse_body_mapping(const Skeleton& skeleton, std::string_view text,
                             const std::filesystem::path& name_for_errors);
// Builds one from the built-in mapping of the skeleton's family (cgspeed/MotionBuilder, 3dsMax,
// Second Life, CC_Base), detected from joint names, else from the automatic mapping
// (auto_mapping.hpp); throws Error when the skeleton is not humanoid.
BodyModel build_body_model(const Skeleton& skeleton);
// The mapping text that build_body_model(skeleton) parses: the built-in file's, else the
// automatic one (Skeleton::auto_mapping, or derived from the rest pose).
std::string body_mapping_text(const Skeleton& skeleton);
// Which built-in family a skeleton belongs to ("cgspeed", "3dsmax", "secondlife", "ccbase"), or
// "auto" when none fits (the automatic mapping, which refuses a skeleton that is not humanoid).
std::string detect_skeleton_family(const Skeleton& skeleton);

// The built-in mappings, embedded; data/body/<file_name> holds the same text for users to copy.
struct BuiltinMapping {
  std::string_view family;
  std::string_view file_name;
  std::string_view text;
};
std::span<const BuiltinMapping> builtin_mappings();

// The 15 HumanEva virtual markers, in this order: pelvis, left/right hip, left/right knee,
// left/right ankle, left/right shoulder, left/right elbow, left/right wrist, neck, head top.
std::span<const std::string_view> humaneva_marker_names();
// World positions (metres, Y up) of the 15 markers for one frame; throws Error when the body
// has no markers.
std::vector<glm::dvec3> humaneva_markers(const Skeleton& skeleton, const BodyModel& body,
                                         std::span<const double> frame);

}  // namespace hypotrack
