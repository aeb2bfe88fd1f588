#include "hypotrack/model/pose.hpp"

#include <algorithm>
#include <cmath>
#include <glm/gtc/quaternion.hpp>
#include <fmt/format.h>
#include <stdexcept>

#include "hypotrack/model/body_model.hpp"
#include "hypotrack/util/error.hpp"

namespace hypotrack {
namespace {

constexpr double kFullRotationLimit = 180.0;

void check_size(std::span<const double> values, std::size_t expected, const char* what) {
  if (values.size() != expected)
    throw std::invalid_argument(std::string("PoseSpace: ") + what + " has " + std::to_string(values.size()) +
                                " values, expected " + std::to_string(expected));
}

glm::dmat3 axis_rotation(int axis, double radians) {
  glm::dvec3 a(0.0);
  a[axis] = 1.0;
  return glm::dmat3(glm::angleAxis(radians, a));
}

// Angles (radians) of R = R_i(a) · R_j(b) · R_k(c) for three distinct axes i, j, k.
// `m[col][row]` is glm's layout; r(row, col) reads it as a matrix.
glm::dvec3 euler_angles(const glm::dmat3& m, int i, int j, int k) {
  const auto r = [&m](int row, int col) { return m[col][row]; };
  // +1 for an even permutation of (X, Y, Z), -1 for an odd one.
  const double s = ((j - i + 3) % 3 == 1) ? 1.0 : -1.0;
  const double b = std::asin(std::clamp(s * r(i, k), -1.0, 1.0));
  const double a = std::atan2(-s * r(j, k), r(k, k));
  const double c = std::atan2(-s * r(i, j), r(i, i));
  return {a, b, c};
}

void hinge_to_frame(const Hinge& h, double degrees, std::span<double> frame) {
  const glm::dmat3 rot(glm::angleAxis(glm::radians(degrees), h.axis));
  const glm::dvec3 angles = euler_angles(rot, h.axes[0], h.axes[1], h.axes[2]);
  for (int n = 0; n < 3; ++n) frame[static_cast<std::size_t>(h.channels[n])] = glm::degrees(angles[n]);
}

// The twist of the joint's rotation about the hinge axis, in (-180, 180].
double hinge_from_frame(const Hinge& h, std::span<const double> frame) {
  glm::dmat3 rot(1.0);
  for (int n = 0; n < 3; ++n)
    rot = rot * axis_rotation(h.axes[n], glm::radians(frame[static_cast<std::size_t>(h.channels[n])]));
  const glm::dquat q = glm::quat_cast(rot);
  double angle = 2.0 * std::atan2(glm::dot(glm::dvec3(q.x, q.y, q.z), h.axis), q.w);
  if (angle > glm::pi<double>()) angle -= 2.0 * glm::pi<double>();
  if (angle <= -glm::pi<double>()) angle += 2.0 * glm::pi<double>();
  return glm::degrees(angle);
}

// R_root · offset for the root rotation channels' values in `frame` (file axes).
glm::dvec3 pivot_arm(const RootPivot& pivot, std::span<const double> frame) {
  glm::dmat3 rot(1.0);
  for (const auto& [channel, axis] : pivot.rotation)
    rot = rot * axis_rotation(axis, glm::radians(frame[static_cast<std::size_t>(channel)]));
  return rot * pivot.offset;
}

}  // namespace

double wrap_into_limits(double degrees, double lower, double upper) {
  // Past 1e7 degrees (kMaxBvhValue, the largest a BVH may hold) a turn is lost in rounding.
  if (!(std::abs(degrees) <= 1e7) || (degrees >= lower && degrees <= upper)) return degrees;
  const double turns = degrees < lower ? std::ceil((lower - degrees) / 360.0) : std::floor((upper - degrees) / 360.0);
  const double wrapped = degrees + 360.0 * turns;
  return wrapped >= lower && wrapped <= upper ? wrapped : degrees;
}

void PoseSpace::to_frame(std::span<const double> params, std::span<double> frame) const {
  check_size(params, dofs.size(), "parameter vector");
  check_size(frame, base.size(), "frame");
  std::copy(base.begin(), base.end(), frame.begin());
  for (std::size_t d = 0; d < dofs.size(); ++d) {
    if (dofs[d].hinge)
      hinge_to_frame(*dofs[d].hinge, params[d], frame);
    else
      frame[static_cast<std::size_t>(dofs[d].channel)] = params[d];
  }
  if (pivot) {
    const glm::dvec3 arm = pivot_arm(*pivot, frame);
    for (int a = 0; a < 3; ++a) frame[static_cast<std::size_t>(pivot->position[a])] -= arm[a];
  }
}

void PoseSpace::from_frame(std::span<const double> frame, std::span<double> params) const {
  check_size(frame, base.size(), "frame");
  if (params.size() != dofs.size())
    throw std::invalid_argument("PoseSpace: parameter vector has " + std::to_string(params.size()) +
                                " values, expected " + std::to_string(dofs.size()));
  for (std::size_t d = 0; d < dofs.size(); ++d) {
    params[d] = dofs[d].hinge ? hinge_from_frame(*dofs[d].hinge, frame)
                              : frame[static_cast<std::size_t>(dofs[d].channel)];
    if (dofs[d].angular) params[d] = wrap_into_limits(params[d], dofs[d].lower, dofs[d].upper);
  }
  if (pivot) {
    const glm::dvec3 arm = pivot_arm(*pivot, frame);
    for (std::size_t d = 0; d < dofs.size(); ++d)
      for (int a = 0; a < 3; ++a)
        if (!dofs[d].hinge && dofs[d].channel == pivot->position[a]) params[d] += arm[a];
  }
}

int root_joint(const PoseSpace& space, const Skeleton& skeleton) {
  for (const Dof& dof : space.dofs) {
    if (dof.hinge || dof.channel < 0) continue;
    for (std::size_t j = 0; j < skeleton.joints.size(); ++j) {
      const Joint& jt = skeleton.joints[j];
      const int c = dof.channel - jt.first_channel;
      if (c >= 0 && c < static_cast<int>(jt.channels.size()) && !is_rotation(jt.channels[static_cast<std::size_t>(c)]))
        return static_cast<int>(j);
    }
  }
  return 0;
}

void set_root_pivot(PoseSpace& space, const Skeleton& skeleton, const BodyModel& body, int part, double fraction,
                    std::span<const double> frame) {
  if (part < 0 || part >= static_cast<int>(body.parts.size()))
    throw Error(fmt::format("root pivot: part {} is not a part of the body ({} parts)", part, body.parts.size()));
  check_size(frame, static_cast<std::size_t>(skeleton.channel_count), "frame");
  const auto r = static_cast<std::size_t>(root_joint(space, skeleton));
  const Joint& root = skeleton.joints.at(r);
  RootPivot pivot;
  int found = 0;
  for (std::size_t c = 0; c < root.channels.size(); ++c) {
    const int channel = root.first_channel + static_cast<int>(c);
    const int axis = static_cast<int>(root.channels[c]) % 3;   // X, Y, Z of either kind
    if (is_rotation(root.channels[c])) {
      pivot.rotation.push_back({channel, axis});
    } else {
      pivot.position[static_cast<std::size_t>(axis)] = channel;
      ++found;
    }
  }
  if (found != 3) throw Error(fmt::format("root pivot: the root joint '{}' has {} position channels, needs 3", root.name, found));
  // The pivot in metric world coordinates at `frame`, then in the root's own frame and file units:
  // metric = scale · u · file, so a file-unit offset c in the root's frame is uᵀ R_mᵀ (p − t_m) / scale.
  std::vector<glm::dmat4> parts(body.parts.size()), joints(skeleton.joints.size());
  body.part_transforms(skeleton, frame, parts);
  forward_kinematics_metric(skeleton, frame, joints);
  const Part& p = body.parts[static_cast<std::size_t>(part)];
  const glm::dvec3 point(parts[static_cast<std::size_t>(part)] * glm::dvec4(0.0, 0.0, fraction * p.primitive.length, 1.0));
  const glm::dmat3 r_root(joints[r]);
  const glm::dvec3 local = glm::transpose(r_root) * (point - glm::dvec3(joints[r][3]));
  pivot.offset = glm::transpose(skeleton.units.rotation) * local / skeleton.units.scale;
  space.pivot = std::move(pivot);
}

void move_figure(const Skeleton& skeleton, int root, const glm::dmat4& motion, std::span<double> frame) {
  check_size(frame, static_cast<std::size_t>(skeleton.channel_count), "frame");
  const Joint& joint = skeleton.joints.at(static_cast<std::size_t>(root));
  std::vector<int> rotation_axes, rotation_channels;
  std::array<int, 3> position{-1, -1, -1};
  for (std::size_t c = 0; c < joint.channels.size(); ++c) {
    const int channel = joint.first_channel + static_cast<int>(c), axis = static_cast<int>(joint.channels[c]) % 3;
    if (is_rotation(joint.channels[c])) {
      rotation_axes.push_back(axis);
      rotation_channels.push_back(channel);
    } else {
      position[static_cast<std::size_t>(axis)] = channel;
    }
  }
  if (rotation_axes.size() != 3 || rotation_axes[0] == rotation_axes[1] || rotation_axes[1] == rotation_axes[2] ||
      rotation_axes[0] == rotation_axes[2] || std::count(position.begin(), position.end(), -1) > 0)
    throw Error(fmt::format("move figure: joint '{}' needs three position channels and three rotations about distinct axes",
                            joint.name));
  // Metric world = C · file with C = scale · u, so the world's motion is C⁻¹ · motion · C in the file's.
  const glm::dmat3 u = skeleton.units.rotation;
  const glm::dmat3 r_file = glm::transpose(u) * glm::dmat3(motion) * u;
  glm::dmat4 in_file(r_file);
  in_file[3] = glm::dvec4(glm::transpose(u) * glm::dvec3(motion[3]) / skeleton.units.scale, 1.0);
  std::vector<glm::dmat4> world(skeleton.joints.size());
  forward_kinematics(skeleton, frame, world);
  const glm::dmat4 parent = joint.parent < 0 ? glm::dmat4(1.0) : world[static_cast<std::size_t>(joint.parent)];
  const glm::dmat4 local = glm::inverse(parent) * in_file * world[static_cast<std::size_t>(root)];
  const glm::dvec3 angles = euler_angles(glm::dmat3(local), rotation_axes[0], rotation_axes[1], rotation_axes[2]);
  for (int n = 0; n < 3; ++n) {
    frame[static_cast<std::size_t>(rotation_channels[static_cast<std::size_t>(n)])] = glm::degrees(angles[n]);
    frame[static_cast<std::size_t>(position[static_cast<std::size_t>(n)])] = local[3][n];
  }
}

double PoseSpace::limit_penalty(std::span<const double> params) const {
  check_size(params, dofs.size(), "parameter vector");
  double sum = 0.0;
  for (std::size_t d = 0; d < dofs.size(); ++d) {
    const double outside = params[d] < dofs[d].lower ? dofs[d].lower - params[d]
                           : params[d] > dofs[d].upper ? params[d] - dofs[d].upper
                                                       : 0.0;
    sum += outside * outside;
  }
  return sum;
}

PoseSpace full_pose_space(const Skeleton& skeleton, std::span<const double> base) {
  check_size(base, static_cast<std::size_t>(skeleton.channel_count), "base frame");
  PoseSpace space;
  space.base.assign(base.begin(), base.end());
  for (const auto& joint : skeleton.joints)
    for (std::size_t c = 0; c < joint.channels.size(); ++c) {
      Dof& dof = space.dofs.emplace_back();
      dof.name = joint.name + "." + std::string(channel_name(joint.channels[c]));
      dof.channel = joint.first_channel + static_cast<int>(c);
      if (is_rotation(joint.channels[c])) {
        dof.angular = true;
        dof.lower = -kFullRotationLimit;
        dof.upper = kFullRotationLimit;
      }
    }
  return space;
}

PoseSpace roberts22_pose_space(const BodyModel& body, std::span<const double> base) {
  if (body.roberts22.empty())
    throw Error("body model '" + body.family + "' has no roberts22 pose space in its mapping");
  PoseSpace space;
  space.dofs = body.roberts22;
  space.base.assign(base.begin(), base.end());
  return space;
}

PoseSpace roberts22_pose_space(const Skeleton& skeleton, std::span<const double> base) {
  check_size(base, static_cast<std::size_t>(skeleton.channel_count), "base frame");
  return roberts22_pose_space(build_body_model(skeleton), base);
}

}  // namespace hypotrack
