#include "hypotrack/synth/retarget.hpp"

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>

#include "hypotrack/model/auto_mapping.hpp"
#include "hypotrack/util/error.hpp"
#include "hypotrack/util/text_file.hpp"
#include "util/yaml_key.hpp"

namespace hypotrack {
namespace {

// The proper rotation taking unit vector a onto unit vector b about their common normal.
glm::dmat3 minimal_rotation(const glm::dvec3& a, const glm::dvec3& b) {
  const glm::dvec3 v = glm::cross(a, b);
  const double c = glm::dot(a, b), s2 = glm::dot(v, v);
  if (s2 < 1e-18) {
    if (c > 0) return glm::dmat3(1.0);
    // Opposite: turn half way round any axis normal to a.
    glm::dvec3 n = glm::cross(a, std::abs(a.x) < 0.9 ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 1, 0));
    n = glm::normalize(n);
    return 2.0 * glm::outerProduct(n, n) - glm::dmat3(1.0);
  }
  const glm::dmat3 k(0, v.z, -v.y, -v.z, 0, v.x, v.y, -v.x, 0);   // column-major cross-product matrix
  return glm::dmat3(1.0) + k + k * k * ((1 - c) / s2);
}

// Orthonormal frame (columns: up, lateral, up × lateral) from two directions.
glm::dmat3 frame_of(const glm::dvec3& up, const glm::dvec3& lateral) {
  const glm::dvec3 e1 = glm::normalize(up);
  const glm::dvec3 e2 = glm::normalize(lateral - glm::dot(lateral, e1) * e1);
  return glm::dmat3(e1, e2, glm::cross(e1, e2));
}

constexpr int kEndSite = -2;   // automatic_retarget_mapping: a bone that runs to its joint's End Site

}  // namespace

RetargetMapping read_retarget_mapping(const std::filesystem::path& file, const std::string& family) {
  const YAML::Node root = load_yaml(read_text_file(file, text_kind::kRetargetMapping), file);
  // operator[] on a scalar throws yaml-cpp's BadSubscript.
  if (!root.IsMap()) throw Error(fmt::format("{}: expected a map from skeleton families to mappings", file.string()));
  const YAML::Node f = root[family];
  if (!f) throw Error(fmt::format("{}: no mapping for skeleton family '{}'", file.string(), family));
  RetargetMapping m;
  m.family = family;
  try {
    const std::string reference = f["reference"] ? f["reference"].as<std::string>() : "rest";
    if (reference != "rest" && reference != "first")
      throw Error(fmt::format("{}: {}.reference must be rest or first, not '{}'", file.string(), family, reference));
    m.reference_first_frame = reference == "first";
    const auto pair = [&](const char* key, std::string& a, std::string& b) {
      const YAML::Node n = f[key];
      if (!n || !n.IsSequence() || n.size() != 2)
        throw Error(fmt::format("{}: {}.{} must list two BVH joints", file.string(), family, key));
      a = n[0].as<std::string>();
      b = n[1].as<std::string>();
    };
    pair("up", m.up_from, m.up_to);
    pair("lateral", m.lateral_from, m.lateral_to);
    const YAML::Node joints = f["joints"];
    if (!joints || !joints.IsMap()) throw Error(fmt::format("{}: {}.joints is missing", file.string(), family));
    for (const auto& kv : joints) {
      RetargetJoint j;
      j.joint = yaml_key(kv.first, file);
      const YAML::Node& v = kv.second;
      if (!v["rig"] || !v["rig"].IsSequence())
        throw Error(fmt::format("{}: {}.joints.{}.rig must list rig bones", file.string(), family, j.joint));
      j.rig = v["rig"].as<std::vector<std::string>>();
      j.at = v["at"] ? v["at"].as<std::string>() : (j.rig.empty() ? "" : j.rig.front());
      if (j.at.empty()) throw Error(fmt::format("{}: {}.joints.{} needs 'at'", file.string(), family, j.joint));
      if (v["to"]) j.to = v["to"].as<std::string>();
      if (v["stretch"]) j.stretch = v["stretch"].as<bool>();
      m.joints.push_back(std::move(j));
    }
  } catch (const YAML::Exception& e) {
    throw Error(fmt::format("{}: {}: {}", file.string(), family, e.what()));
  }
  return m;
}

RetargetMapping automatic_retarget_mapping(const Skeleton& skeleton, std::span<const double> frames) {
  const Humanoid h = find_humanoid(skeleton, frames);
  RetargetMapping m;
  m.family = std::string(kAutoFamily);
  m.reference_first_frame = true;   // a rest pose need not be a standing figure
  const auto name = [&](int j) { return skeleton.joints.at(static_cast<std::size_t>(j)).name; };
  const auto at_parent = [&](int j) { return glm::length(skeleton.joints.at(static_cast<std::size_t>(j)).offset) * skeleton.units.scale < 1e-3; };
  // A hand, foot or head runs to its End Site when that has a length, else keeps its alignment.
  const auto site = [&](int j) {
    const auto& e = skeleton.joints.at(static_cast<std::size_t>(j)).end_site;
    return e && glm::length(*e) * skeleton.units.scale >= 1e-3 ? kEndSite : -1;
  };
  const auto add = [&](int joint, std::string at, std::vector<std::string> rig, int to, bool stretch = true) {
    m.joints.push_back({name(joint), std::move(at), std::move(rig), to == kEndSite ? "end_site" : to < 0 ? "" : name(to), stretch});
  };
  m.up_from = name(h.pelvis);
  m.up_to = name(h.neck);
  m.lateral_from = name(h.legs[1].thigh);
  m.lateral_to = name(h.legs[0].thigh);

  // The rig's five spine bones shared out in order over the spine joints below the neck; a first
  // spine joint above the pelvis (not on it, as CMU's LowerBack is) leaves the lowest two to the pelvis.
  std::vector<int> spine(h.spine.begin() + 1, std::find(h.spine.begin(), h.spine.end(), h.neck));
  std::vector<std::string> bones{"spine05", "spine04", "spine03", "spine02", "spine01"};
  std::vector<std::string> pelvis{"root", "pelvis.L", "pelvis.R"};
  if (!spine.empty() && !at_parent(spine.front())) {
    pelvis.insert(pelvis.end(), bones.begin(), bones.begin() + 2);
    bones.erase(bones.begin(), bones.begin() + 2);
  }
  add(h.pelvis, "spine05", pelvis, -1);
  std::vector<std::vector<std::string>> groups(spine.size());
  for (std::size_t b = 0; b < bones.size() && !spine.empty(); ++b) groups[b * spine.size() / bones.size()].push_back(bones[b]);
  for (std::size_t i = 0; i < spine.size(); ++i)
    if (!groups[i].empty()) {
      std::size_t next = i + 1;
      while (next < spine.size() && groups[next].empty()) ++next;
      add(spine[i], groups[i].front(), groups[i], next < spine.size() ? spine[next] : h.neck);
    }
  add(h.neck, "neck01", {"neck01", "neck02", "neck03"}, h.head);
  add(h.head, "head", {"head"}, site(h.head), false);

  for (int i = 0; i < 2; ++i) {
    const std::string s = i == 0 ? ".L" : ".R";
    const HumanoidArm& a = h.arms[static_cast<std::size_t>(i)];
    if (a.clavicle >= 0) add(a.clavicle, at_parent(a.clavicle) ? "spine01" : "clavicle" + s, {"clavicle" + s, "shoulder01" + s}, a.upper);
    add(a.upper, "upperarm01" + s, {"upperarm01" + s, "upperarm02" + s}, a.fore);
    add(a.fore, "lowerarm01" + s, {"lowerarm01" + s, "lowerarm02" + s}, a.hand);
    add(a.hand, "wrist" + s, {"wrist" + s}, a.hand_to >= 0 ? a.hand_to : site(a.hand), false);
    const HumanoidLeg& l = h.legs[static_cast<std::size_t>(i)];
    add(l.thigh, "upperleg01" + s, {"upperleg01" + s, "upperleg02" + s}, l.knee);
    add(l.knee, "lowerleg01" + s, {"lowerleg01" + s, "lowerleg02" + s}, l.ankle);
    add(l.ankle, "foot" + s, {"foot" + s}, l.toe >= 0 ? l.toe : site(l.ankle), false);
    if (l.toe >= 0) {
      std::vector<std::string> toes;
      for (int t = 1; t <= 5; ++t) toes.push_back(fmt::format("toe{}-1{}", t, s));
      add(l.toe, "toe3-1" + s, toes, -1);
    }
  }
  return m;
}

SkinnedBody::SkinnedBody(const HumanMesh& mesh, const Skeleton& skeleton, const RetargetMapping& mapping,
                         std::span<const double> reference)
    : skeleton_(&skeleton) {
  const auto where = [&](const std::string& what) { return fmt::format("retarget mapping '{}': {}", mapping.family, what); };
  const auto bvh_joint = [&](const std::string& name) {
    const int j = skeleton.find(name);
    if (j < 0) throw Error(where(fmt::format("the skeleton has no joint '{}'", name)));
    return j;
  };
  const auto rig_bone = [&](const std::string& name) {
    const int b = mesh.find_bone(name);
    if (b < 0) throw Error(where(fmt::format("the rig has no bone '{}'", name)));
    return b;
  };

  // Drivers in skeleton order, so that a driver's ancestors come first.
  std::vector<const RetargetJoint*> entries;
  for (const auto& e : mapping.joints) entries.push_back(&e);
  for (const auto* e : entries) bvh_joint(e->joint);
  std::sort(entries.begin(), entries.end(),
            [&](const RetargetJoint* a, const RetargetJoint* b) { return skeleton.find(a->joint) < skeleton.find(b->joint); });
  const auto driver_of_joint = [&](int joint) {
    for (std::size_t d = 0; d < entries.size(); ++d)
      if (skeleton.find(entries[d]->joint) == joint) return static_cast<int>(d);
    return -1;
  };

  bone_driver_.assign(mesh.bones.size(), -1);
  for (std::size_t d = 0; d < entries.size(); ++d) {
    driver_joint_.push_back(skeleton.find(entries[d]->joint));
    for (const auto& name : entries[d]->rig) bone_driver_[static_cast<std::size_t>(rig_bone(name))] = static_cast<int>(d);
  }
  for (std::size_t b = 0; b < mesh.bones.size(); ++b) {
    if (bone_driver_[b] >= 0) continue;
    const int parent = mesh.bones[b].parent;
    if (parent < 0) throw Error(where(fmt::format("the rig's root bone '{}' is not mapped", mesh.bones[b].name)));
    bone_driver_[b] = bone_driver_[static_cast<std::size_t>(parent)];
  }

  // Reference pose of the skeleton, metric.
  const std::vector<double> rest = rest_frame(skeleton);
  const std::span<const double> ref = mapping.reference_first_frame ? reference : std::span<const double>(rest);
  if (ref.size() != static_cast<std::size_t>(skeleton.channel_count)) throw Error(where("the reference frame has the wrong size"));
  std::vector<glm::dmat4> world(skeleton.joints.size());
  forward_kinematics_metric(skeleton, ref, world);
  const auto bvh_pos = [&](int j) { return glm::dvec3(world[static_cast<std::size_t>(j)][3]); };

  // Mesh and skeleton ends of each driver's bone (unscaled mesh).
  struct Bone {
    glm::dvec3 mesh_from, mesh_to, bvh_from, bvh_to;
    bool has_to = false;
  };
  std::vector<Bone> bones(entries.size());
  double bvh_length = 0, mesh_length = 0;
  for (std::size_t d = 0; d < entries.size(); ++d) {
    const RetargetJoint& e = *entries[d];
    Bone& b = bones[d];
    const int j = driver_joint_[d];
    b.mesh_from = mesh.bone_head(rig_bone(e.at));
    b.bvh_from = bvh_pos(j);
    if (e.to.empty()) continue;
    b.has_to = true;
    if (e.to == "end_site") {
      const auto& site = skeleton.joints[static_cast<std::size_t>(j)].end_site;
      if (!site) throw Error(where(fmt::format("joint '{}' has no End Site", e.joint)));
      b.mesh_to = mesh.bone_tail(rig_bone(e.at));
      b.bvh_to = glm::dvec3(world[static_cast<std::size_t>(j)] *
                            glm::dvec4(skeleton.units.rotation * (skeleton.units.scale * *site), 1.0));
    } else {
      // A mapped `to` is met at its own rig joint; any other joint at the tail of bone `at`.
      const int tj = bvh_joint(e.to);
      const int t = driver_of_joint(tj);
      b.mesh_to = t >= 0 ? mesh.bone_head(rig_bone(entries[static_cast<std::size_t>(t)]->at)) : mesh.bone_tail(rig_bone(e.at));
      b.bvh_to = bvh_pos(tj);
    }
    if (glm::length(b.mesh_to - b.mesh_from) < 1e-6 || glm::length(b.bvh_to - b.bvh_from) < 1e-6)
      throw Error(where(fmt::format("the bone of '{}' has zero length", e.joint)));
    if (e.stretch) {
      bvh_length += glm::length(b.bvh_to - b.bvh_from);
      mesh_length += glm::length(b.mesh_to - b.mesh_from);
    }
  }
  // Girth follows the overall size; lengths are then matched bone by bone.
  girth_scale_ = mesh_length > 0 ? std::clamp(bvh_length / mesh_length, 0.7, 1.4) : 1.0;
  rest_.resize(mesh.rest.size());
  for (std::size_t v = 0; v < rest_.size(); ++v) rest_[v] = girth_scale_ * mesh.rest[v];

  const auto mesh_pos = [&](const std::string& joint) {
    const int d = driver_of_joint(bvh_joint(joint));
    if (d < 0) throw Error(where(fmt::format("'{}' is not mapped", joint)));
    return std::pair{girth_scale_ * bones[static_cast<std::size_t>(d)].mesh_from, bones[static_cast<std::size_t>(d)].bvh_from};
  };
  const auto [mu0, bu0] = mesh_pos(mapping.up_from);
  const auto [mu1, bu1] = mesh_pos(mapping.up_to);
  const auto [ml0, bl0] = mesh_pos(mapping.lateral_from);
  const auto [ml1, bl1] = mesh_pos(mapping.lateral_to);
  const glm::dmat3 align_root = frame_of(bu1 - bu0, bl1 - bl0) * glm::transpose(frame_of(mu1 - mu0, ml1 - ml0));

  std::vector<glm::dmat3> align(entries.size());
  bind_.resize(entries.size());
  for (std::size_t d = 0; d < entries.size(); ++d) {
    const Bone& b = bones[d];
    const glm::dvec3 m = girth_scale_ * b.mesh_from;
    glm::dmat3 scale(1.0);
    if (b.has_to) {
      const glm::dvec3 mesh_dir = glm::normalize(b.mesh_to - b.mesh_from);
      align[d] = minimal_rotation(align_root * mesh_dir, glm::normalize(b.bvh_to - b.bvh_from)) * align_root;
      if (entries[d]->stretch) {
        const double s = std::clamp(glm::length(b.bvh_to - b.bvh_from) / (girth_scale_ * glm::length(b.mesh_to - b.mesh_from)), 0.5, 2.0);
        scale += (s - 1.0) * glm::outerProduct(mesh_dir, mesh_dir);
      }
    } else {
      align[d] = align_root;
      for (int p = skeleton.joints[static_cast<std::size_t>(driver_joint_[d])].parent; p >= 0;
           p = skeleton.joints[static_cast<std::size_t>(p)].parent)
        if (const int pd = driver_of_joint(p); pd >= 0) {
          align[d] = align[static_cast<std::size_t>(pd)];
          break;
        }
    }
    const glm::dmat3 bs = glm::transpose(glm::dmat3(world[static_cast<std::size_t>(driver_joint_[d])])) * align[d] * scale;
    glm::dmat4 t(bs);
    t[3] = glm::dvec4(-(bs * m), 1.0);
    bind_[d] = t;
  }

  // Rig weights gathered per driver, the four largest kept.
  weights_.resize(mesh.weights.size());
  for (std::size_t v = 0; v < mesh.weights.size(); ++v) {
    std::vector<std::pair<int, double>> w;
    for (const auto& [bone, weight] : mesh.weights[v]) {
      const int d = bone_driver_[static_cast<std::size_t>(bone)];
      auto it = std::find_if(w.begin(), w.end(), [&](const auto& p) { return p.first == d; });
      if (it == w.end()) w.emplace_back(d, weight);
      else it->second += weight;
    }
    std::sort(w.begin(), w.end(), [](const auto& a, const auto& b) { return a.second > b.second || (a.second == b.second && a.first < b.first); });
    if (w.size() > 4) w.resize(4);
    double sum = 0;
    for (const auto& p : w) sum += p.second;
    for (auto& p : w) p.second /= sum;
    weights_[v] = std::move(w);
  }
}

void SkinnedBody::driver_transforms(std::span<const double> frame, std::vector<glm::dmat4>& out) const {
  std::vector<glm::dmat4> world(skeleton_->joints.size());
  forward_kinematics_metric(*skeleton_, frame, world);
  out.resize(bind_.size());
  for (std::size_t d = 0; d < bind_.size(); ++d) out[d] = world[static_cast<std::size_t>(driver_joint_[d])] * bind_[d];
}

glm::dvec3 SkinnedBody::skin_point(const glm::dvec3& rest, std::span<const std::pair<int, double>> weights,
                                   std::span<const glm::dmat4> transforms) const {
  glm::dvec3 p(0.0);
  for (const auto& [d, w] : weights) p += w * glm::dvec3(transforms[static_cast<std::size_t>(d)] * glm::dvec4(rest, 1.0));
  return p;
}

void SkinnedBody::pose(std::span<const double> frame, std::vector<glm::vec3>& out) const {
  std::vector<glm::dmat4> t;
  driver_transforms(frame, t);
  std::vector<glm::mat4> tf(t.begin(), t.end());
  out.resize(rest_.size());
  for (std::size_t v = 0; v < rest_.size(); ++v) {
    const glm::vec4 r(glm::vec3(rest_[v]), 1.0f);
    glm::vec3 p(0.0f);
    for (const auto& [d, w] : weights_[v]) p += static_cast<float>(w) * glm::vec3(tf[static_cast<std::size_t>(d)] * r);
    out[v] = p;
  }
}

}  // namespace hypotrack
