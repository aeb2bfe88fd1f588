#include "hypotrack/track/search_space.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <numbers>

#include "hypotrack/util/error.hpp"

namespace hypotrack {
namespace {

// "<joint>.<channel>" or "<joint>.hinge" → joint index.
int dof_joint(const Dof& dof, const Skeleton& skeleton) {
  const auto dot = dof.name.rfind('.');
  const int joint = skeleton.find(std::string_view(dof.name).substr(0, dot == std::string::npos ? dof.name.size() : dot));
  if (joint < 0) throw Error(fmt::format("search space: DOF '{}' names no joint of the skeleton", dof.name));
  return joint;
}

bool is_translation(const Dof& dof, const Skeleton& skeleton) {
  if (dof.hinge) return false;
  for (const Joint& j : skeleton.joints)
    if (dof.channel >= j.first_channel && dof.channel < j.first_channel + static_cast<int>(j.channels.size()))
      return !is_rotation(j.channels[static_cast<std::size_t>(dof.channel - j.first_channel)]);
  throw Error(fmt::format("search space: DOF '{}' has channel {} outside the skeleton's {}", dof.name, dof.channel,
                          skeleton.channel_count));
}

double half_width(const Primitive& p) {
  const double r = std::min(p.radius0.x, p.radius0.y);
  return p.kind == PrimitiveKind::Cone ? r * (1.0 + p.taper) / 2.0 : r;
}

}  // namespace

void SearchSpace::validate() const {
  const auto n = static_cast<std::size_t>(dims);
  if (dims <= 0) throw Error("search space: dims must be positive");
  if (names.size() != n) throw Error(fmt::format("search space: names has {} entries for {} dims", names.size(), dims));
  if (lower.size() != n || upper.size() != n)
    throw Error(fmt::format("search space: lower/upper have {}/{} entries for {} dims", lower.size(), upper.size(), dims));
  if (step.size() != n) throw Error(fmt::format("search space: step has {} entries for {} dims", step.size(), dims));
  if (!angular.empty() && angular.size() != n)
    throw Error(fmt::format("search space: angular has {} entries for {} dims", angular.size(), dims));
  for (std::size_t d = 0; d < n; ++d) {
    if (!(lower[d] <= upper[d])) throw Error(fmt::format("search space: {} has lower limit above upper", names[d]));
    if (!(step[d] > 0.0) || !std::isfinite(step[d]))
      throw Error(fmt::format("search space: {} has step {} (must be positive and finite)", names[d], step[d]));
  }
  std::vector<int> seen(n, 0);
  for (std::size_t l = 0; l < levels.size(); ++l) {
    if (levels[l].empty()) throw Error(fmt::format("search space: levels[{}] is empty", l));
    for (int d : levels[l]) {
      if (d < 0 || d >= dims) throw Error(fmt::format("search space: levels[{}] holds DOF {} outside 0..{}", l, d, dims - 1));
      ++seen[static_cast<std::size_t>(d)];
    }
  }
  for (std::size_t d = 0; d < n; ++d)
    if (seen[d] != 1) throw Error(fmt::format("search space: {} is in {} levels (must be in exactly one)", names[d], seen[d]));
}

double SearchSpace::clamped(std::size_t dof, double value) const {
  if (!angular.empty() && angular[dof]) value = wrap_into_limits(value, lower[dof], upper[dof]);
  return std::clamp(value, lower[dof], upper[dof]);
}

void SearchSpace::clamp(std::span<double> x) const {
  const auto n = static_cast<std::size_t>(dims);
  for (std::size_t i = 0; i < x.size(); ++i) x[i] = clamped(i % n, x[i]);
}

bool SearchSpace::inside(std::span<const double> x) const {
  const auto n = static_cast<std::size_t>(dims);
  for (std::size_t i = 0; i < x.size(); ++i)
    if (!(x[i] >= lower[i % n] && x[i] <= upper[i % n])) return false;
  return true;
}

LimbExtent limb_extent(const PoseSpace& space, const Skeleton& skeleton, const BodyModel& body, int joint) {
  std::vector<bool> driven(skeleton.joints.size(), false);
  for (const Dof& dof : space.dofs) driven[static_cast<std::size_t>(dof_joint(dof, skeleton))] = true;
  // A joint belongs to the limb when its path up to `joint` meets no other driven joint.
  auto in_limb = [&](int j) {
    for (; j >= 0; j = skeleton.joints[static_cast<std::size_t>(j)].parent) {
      if (j == joint) return true;
      if (driven[static_cast<std::size_t>(j)]) return false;
    }
    return false;
  };
  LimbExtent best;
  for (std::size_t p = 0; p < body.parts.size(); ++p) {
    const Part& part = body.parts[p];
    if (!in_limb(part.bone) || part.primitive.length <= best.length) continue;
    best = {static_cast<int>(p), half_width(part.primitive), part.primitive.length};
  }
  if (best.part < 0)
    throw Error(fmt::format("search space: joint '{}' carries no body part", skeleton.joints.at(static_cast<std::size_t>(joint)).name));
  return best;
}

SearchSpace roberts_search_space(const PoseSpace& space, const Skeleton& skeleton, const BodyModel& body) {
  SearchSpace s;
  s.dims = space.size();
  int translation_level = -1, rotation_level = -1;   // of the root; the other joints' levels by joint
  std::vector<int> joint_level(skeleton.joints.size(), -1);
  const int root_joint_index = root_joint(space, skeleton);
  for (int d = 0; d < s.dims; ++d) {
    const Dof& dof = space.dofs[static_cast<std::size_t>(d)];
    const int joint = dof_joint(dof, skeleton);
    const LimbExtent limb = limb_extent(space, skeleton, body, joint);
    const bool translation = is_translation(dof, skeleton);
    s.names.push_back(dof.name);
    s.lower.push_back(dof.lower);
    s.upper.push_back(dof.upper);
    s.angular.push_back(dof.angular);
    s.step.push_back(translation ? limb.half_width / skeleton.units.scale
                                 : std::atan(limb.half_width / limb.length) * 180.0 / std::numbers::pi);
    // The root's translations and rotations are two levels (64 samples each rather than 4096).
    const bool root = joint == root_joint_index;
    int& level = root ? (translation ? translation_level : rotation_level) : joint_level[static_cast<std::size_t>(joint)];
    if (level < 0) {
      level = static_cast<int>(s.levels.size());
      s.levels.emplace_back();
    }
    s.levels[static_cast<std::size_t>(level)].push_back(d);
  }
  s.validate();
  return s;
}

}  // namespace hypotrack
