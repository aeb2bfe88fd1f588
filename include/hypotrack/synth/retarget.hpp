#pragma once
// Retargeting the MakeHuman mesh onto a BVH skeleton: a data file (data/synth/retarget.yaml)
// maps rig bones to BVH joints per skeleton family; the rest mesh is scaled to the skeleton's
// size and bone lengths, then posed per frame by linear blend skinning.
#include <filesystem>
#include <glm/glm.hpp>
#include <span>
#include <string>
#include <vector>

#include "hypotrack/model/skeleton.hpp"
#include "hypotrack/synth/human_mesh.hpp"

namespace hypotrack {

// One BVH joint driving some rig bones (docs/synth.md). The joint sits at the head of rig bone
// `at`; its bone runs to BVH joint `to` (or its End Site), along which the mesh is stretched to
// the BVH bone's length unless `stretch` is false. Without `to` the joint keeps the alignment of
// its nearest driving ancestor.
struct RetargetJoint {
  std::string joint;               // BVH joint name
  std::string at;                  // rig bone whose head is the joint
  std::vector<std::string> rig;    // rig bones it drives (their unlisted rig descendants follow)
  std::string to;                  // BVH joint, "end_site", or empty
  bool stretch = true;
};

struct RetargetMapping {
  std::string family;
  bool reference_first_frame = false;   // align at the first frame rather than the rest pose
  std::string up_from, up_to;           // BVH joints spanning the trunk (mesh: their `at` heads)
  std::string lateral_from, lateral_to; // right to left hip
  std::vector<RetargetJoint> joints;
};

// The mapping of `family` from a retarget file; errors name the file and the key.
RetargetMapping read_retarget_mapping(const std::filesystem::path& file, const std::string& family);
// The mapping of a skeleton of the automatic body family ("auto", model/auto_mapping.hpp), from
// the joints find_humanoid finds (`frames` as it takes them), as the built-in families' entries
// map theirs; aligned at the first frame. Throws Error when the skeleton is not humanoid.
RetargetMapping automatic_retarget_mapping(const Skeleton& skeleton, std::span<const double> frames);

// The mesh fitted to one skeleton. Construction checks every name against the mesh and the
// skeleton (Error naming the file's family and the name).
class SkinnedBody {
public:
  // `reference` (the BVH file's frame 0) is where mesh and skeleton are aligned when the mapping says
  // `reference: first` (else the rest pose is used and `reference` is ignored).
  SkinnedBody(const HumanMesh& mesh, const Skeleton& skeleton, const RetargetMapping& mapping,
              std::span<const double> reference);

  // Skinned vertex positions (metres, Y up) of the mesh for one frame of channel values.
  void pose(std::span<const double> frame, std::vector<glm::vec3>& out) const;
  // The same for any points given as (driver, weight) lists in the fitted rest space.
  glm::dvec3 skin_point(const glm::dvec3& rest, std::span<const std::pair<int, double>> weights,
                        std::span<const glm::dmat4> transforms) const;
  // One transform per driver (fitted rest space → world) for a frame.
  void driver_transforms(std::span<const double> frame, std::vector<glm::dmat4>& out) const;

  const std::vector<glm::dvec3>& fitted_rest() const { return rest_; }     // scaled mesh, metres
  const std::vector<int>& driver_joints() const { return driver_joint_; }  // BVH joint per driver
  int driver_of_bone(int rig_bone) const { return bone_driver_[static_cast<std::size_t>(rig_bone)]; }
  double girth_scale() const { return girth_scale_; }
  // Per vertex: (driver, weight), at most four, summing to 1.
  const std::vector<std::vector<std::pair<int, double>>>& vertex_weights() const { return weights_; }

private:
  const Skeleton* skeleton_;
  std::vector<glm::dvec3> rest_;
  std::vector<int> driver_joint_;
  std::vector<glm::dmat4> bind_;        // per driver: B·S·T(-m), fitted rest → joint frame
  std::vector<int> bone_driver_;
  std::vector<std::vector<std::pair<int, double>>> weights_;
  double girth_scale_ = 1.0;
};

}  // namespace hypotrack
