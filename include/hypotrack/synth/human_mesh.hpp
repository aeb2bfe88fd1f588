#pragma once
// The MakeHuman base mesh with its default rig and skin weights (data/mesh/makehuman, CC0):
// the synthetic subject, deliberately not hypotrack's own primitive body.
#include <filesystem>
#include <glm/glm.hpp>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace hypotrack {

struct RigBone {
  std::string name;
  int parent = -1;           // index into HumanMesh::bones; -1 for the rig's root
  std::string head, tail;    // rig joint names (keys of HumanMesh::joint_vertices)
};

struct HumanMesh {
  std::vector<glm::dvec3> rest;            // every OBJ vertex, metres, Y up, facing +Z
  std::vector<glm::uvec3> triangles;       // the `body` group, quads split, indices into rest
  std::vector<RigBone> bones;              // parents precede children
  std::vector<std::string> joint_names;    // rig joints (joint-cube centres)
  std::vector<std::vector<int>> joint_vertices;                 // per rig joint: its cube's vertices
  std::vector<std::vector<std::pair<int, double>>> weights;     // per vertex: (bone, weight), summing to 1

  int find_bone(std::string_view name) const;    // -1 when absent
  int find_joint(std::string_view name) const;   // -1 when absent
  glm::dvec3 joint_position(int joint) const;    // mean of the cube's rest vertices
  glm::dvec3 bone_head(int bone) const { return joint_position(find_joint(bones[static_cast<std::size_t>(bone)].head)); }
  glm::dvec3 bone_tail(int bone) const { return joint_position(find_joint(bones[static_cast<std::size_t>(bone)].tail)); }
};

// Reads base.obj, default.mhskel and default_weights.mhw from `dir` (MakeHuman units, decimetres,
// become metres). Throws Error naming the file and place on malformed input.
HumanMesh load_human_mesh(const std::filesystem::path& dir);

// The morph targets in dir/targets (file stems, sorted).
std::vector<std::string> morph_target_names(const std::filesystem::path& dir);
// Adds `weight` × the target dir/targets/<name>.target ("index dx dy dz" lines, decimetres) to
// the rest vertices; joint cubes move with it, so the rig follows the shape.
void apply_morph_target(HumanMesh& mesh, const std::filesystem::path& dir, const std::string& name, double weight);

}  // namespace hypotrack
