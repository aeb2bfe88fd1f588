#include "hypotrack/model/skeleton.hpp"

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <glm/gtc/matrix_transform.hpp>
#include <stdexcept>

namespace hypotrack {
namespace {

constexpr std::array<std::string_view, 6> kChannelNames = {"Xposition", "Yposition", "Zposition",
                                                           "Xrotation", "Yrotation", "Zrotation"};

int axis_of(Channel c) { return static_cast<int>(c) % 3; }

// Rotation about a file axis by `degrees`, exact at multiples of 90° so that rest poses stay exact.
glm::dmat4 axis_rotation(int axis, double degrees) {
  const double r = glm::radians(degrees);
  double c = std::cos(r), s = std::sin(r);
  if (std::fmod(degrees, 90.0) == 0.0) {
    c = std::round(c);
    s = std::round(s);
  }
  glm::dmat4 m(1.0);  // glm is column-major: m[column][row]
  const int a = (axis + 1) % 3, b = (axis + 2) % 3;
  m[a][a] = c;
  m[b][a] = -s;
  m[a][b] = s;
  m[b][b] = c;
  return m;
}

// A rotation matrix from its rows (integer entries only, so exact).
glm::dmat3 from_rows(glm::dvec3 r0, glm::dvec3 r1, glm::dvec3 r2) {
  return glm::transpose(glm::dmat3(r0, r1, r2));
}

std::string lower(std::string_view s) {
  std::string out(s);
  for (auto& ch : out) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  return out;
}

// Bones that end at a knee, ankle or foot (or in a "leg" joint) run down the leg in every naming
// scheme we know: cgspeed (LeftUpLeg, LeftLeg, LeftFoot), 3dsMax (LeftKnee, LeftAnkle),
// Second Life (lShin, lFoot), CC_Base (L_Calf, L_Foot). Toes point forward, so they are left out.
bool ends_leg_bone(std::string_view name) {
  const auto n = lower(name);
  if (n.find("toe") != std::string::npos) return false;
  for (std::string_view key : {"knee", "leg", "shin", "calf", "ankle", "foot"})
    if (n.find(key) != std::string::npos) return true;
  return false;
}

double median(std::vector<double> v) {
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

// Metres spanned by joints and End Sites along up on a standing adult of about 1.7 m: joints sit
// inside the body (ankles above the sole, the head's End Site short of the crown). Measured on the
// shared CMU files: 1.36–1.76 m at their true units.
constexpr double kStature = 1.5;
constexpr double kSnapFactor = 1.5;    // snap to a unit factor within this ratio of the estimate
constexpr int kMaxSampledFrames = 240; // frames looked at by detect_unit_frame

}  // namespace

std::string_view channel_name(Channel c) { return kChannelNames[static_cast<std::size_t>(c)]; }

std::optional<Channel> parse_channel(std::string_view s) {
  for (std::size_t i = 0; i < kChannelNames.size(); ++i)
    if (kChannelNames[i] == s) return static_cast<Channel>(i);
  return std::nullopt;
}

int Skeleton::find(std::string_view name) const {
  for (std::size_t i = 0; i < joints.size(); ++i)
    if (joints[i].name == name) return static_cast<int>(i);
  return -1;
}

std::vector<int> Skeleton::children(int joint) const {
  std::vector<int> out;
  for (std::size_t i = 0; i < joints.size(); ++i)
    if (joints[i].parent == joint) out.push_back(static_cast<int>(i));
  return out;
}

bool Skeleton::has_position_channels(int joint) const {
  const auto& ch = joints.at(static_cast<std::size_t>(joint)).channels;
  return std::any_of(ch.begin(), ch.end(), [](Channel c) { return !is_rotation(c); });
}

glm::dmat4 local_transform(const Joint& joint, std::span<const double> frame) {
  if (joint.first_channel < 0 || static_cast<std::size_t>(joint.first_channel) + joint.channels.size() > frame.size())
    throw std::invalid_argument("local_transform: frame too short for joint " + joint.name);
  // Position channels replace the matching OFFSET component; the translation comes first
  // whatever the listed order, then the rotations in listed order (column vectors).
  glm::dvec3 t = joint.offset;
  for (std::size_t i = 0; i < joint.channels.size(); ++i)
    if (!is_rotation(joint.channels[i])) t[axis_of(joint.channels[i])] = frame[joint.first_channel + i];
  glm::dmat4 m = glm::translate(glm::dmat4(1.0), t);
  for (std::size_t i = 0; i < joint.channels.size(); ++i)
    if (is_rotation(joint.channels[i]))
      m = m * axis_rotation(axis_of(joint.channels[i]), frame[joint.first_channel + i]);
  return m;
}

void forward_kinematics(const Skeleton& skeleton, std::span<const double> frame, std::span<glm::dmat4> world) {
  if (world.size() != skeleton.joints.size())
    throw std::invalid_argument("forward_kinematics: world.size() != joints.size()");
  for (std::size_t j = 0; j < skeleton.joints.size(); ++j) {
    const auto& joint = skeleton.joints[j];
    const auto local = local_transform(joint, frame);
    world[j] = joint.parent < 0 ? local : world[static_cast<std::size_t>(joint.parent)] * local;
  }
}

void forward_kinematics_metric(const Skeleton& skeleton, std::span<const double> frame,
                               std::span<glm::dmat4> world) {
  forward_kinematics(skeleton, frame, world);
  const glm::dmat3 u = skeleton.units.rotation;
  for (auto& m : world) {
    const glm::dmat3 r = u * glm::dmat3(m) * glm::transpose(u);
    const glm::dvec3 t = skeleton.units.scale * (u * glm::dvec3(m[3]));
    m = glm::dmat4(r);
    m[3] = glm::dvec4(t, 1.0);
  }
}

std::vector<double> rest_frame(const Skeleton& skeleton) {
  std::vector<double> frame(static_cast<std::size_t>(skeleton.channel_count), 0.0);
  for (const auto& joint : skeleton.joints)
    for (std::size_t i = 0; i < joint.channels.size(); ++i)
      if (!is_rotation(joint.channels[i])) frame[joint.first_channel + i] = joint.offset[axis_of(joint.channels[i])];
  return frame;
}

glm::dmat3 up_axis_rotation(int up, bool negative) {
  using V = glm::dvec3;
  switch (up * 2 + (negative ? 1 : 0)) {
    case 0: return from_rows(V(0, -1, 0), V(1, 0, 0), V(0, 0, 1));   // +X up: 90° about Z
    case 1: return from_rows(V(0, 1, 0), V(-1, 0, 0), V(0, 0, 1));   // -X up: -90° about Z
    case 2: return glm::dmat3(1.0);                                   // +Y up
    case 3: return from_rows(V(1, 0, 0), V(0, -1, 0), V(0, 0, -1));  // -Y up: 180° about X
    case 4: return from_rows(V(1, 0, 0), V(0, 0, 1), V(0, -1, 0));   // +Z up: -90° about X
    case 5: return from_rows(V(1, 0, 0), V(0, 0, -1), V(0, 1, 0));   // -Z up: 90° about X
    default: throw std::invalid_argument("up_axis_rotation: axis must be 0, 1 or 2");
  }
}

std::string up_axis_name(const UnitFrame& units) {
  // The file axis that lands on +Y is row 1 of the rotation.
  const glm::dvec3 row(units.rotation[0][1], units.rotation[1][1], units.rotation[2][1]);
  int a = 0;
  for (int i = 1; i < 3; ++i)
    if (std::abs(row[i]) > std::abs(row[a])) a = i;
  return std::string(row[a] < 0 ? "-" : "") + "xyz"[a];
}

UnitFrame detect_unit_frame(const Skeleton& skeleton) { return detect_unit_frame(skeleton, {}); }

namespace {

// Calls visit(points) with the world points (joints, then End Sites) of each sampled frame, in
// file units and axes, and returns the summed leg-bone vectors over those frames.
template <class Visit>
glm::dvec3 sample_frames(const Skeleton& skeleton, std::span<const double> frames, Visit visit) {
  const auto n = static_cast<std::size_t>(skeleton.channel_count);
  std::vector<double> rest;
  std::size_t count = n == 0 ? 0 : frames.size() / n;
  if (count == 0) {
    rest = rest_frame(skeleton);
    frames = rest;
    count = 1;
  }
  const std::size_t step = std::max<std::size_t>(1, (count + kMaxSampledFrames - 1) / kMaxSampledFrames);
  glm::dvec3 legs(0.0);
  std::vector<glm::dmat4> world(skeleton.joints.size());
  std::vector<glm::dvec3> points;
  for (std::size_t k = 0; k < count; k += step) {
    forward_kinematics(skeleton, frames.subspan(k * n, n), world);
    points.clear();
    for (std::size_t j = 0; j < skeleton.joints.size(); ++j) {
      const auto& joint = skeleton.joints[j];
      points.emplace_back(world[j][3]);
      if (joint.end_site) points.emplace_back(world[j] * glm::dvec4(*joint.end_site, 1.0));
      if (joint.parent >= 0 && ends_leg_bone(joint.name))
        legs += glm::dvec3(world[j][3]) - glm::dvec3(world[static_cast<std::size_t>(joint.parent)][3]);
    }
    visit(points);
  }
  return legs;
}

}  // namespace

double figure_stature(const Skeleton& skeleton, std::span<const double> frames, const glm::dmat3& to_y_up) {
  std::vector<double> statures;
  sample_frames(skeleton, frames, [&](const std::vector<glm::dvec3>& points) {
    double lo = INFINITY, hi = -INFINITY;
    for (const auto& p : points) {
      const double h = (to_y_up * p).y;
      lo = std::min(lo, h);
      hi = std::max(hi, h);
    }
    if (!points.empty()) statures.push_back(hi - lo);
  });
  return statures.empty() ? 0.0 : median(std::move(statures));
}

UnitFrame detect_unit_frame(const Skeleton& skeleton, std::span<const double> frames) {
  UnitFrame units;
  // Up is the signed axis nearest to minus the summed leg bones; BVH's own +Y without legs.
  const glm::dvec3 legs = sample_frames(skeleton, frames, [](const std::vector<glm::dvec3>&) {});
  if (glm::length(legs) > 0.0) {
    int a = 0;
    for (int i = 1; i < 3; ++i)
      if (std::abs(legs[i]) > std::abs(legs[a])) a = i;
    units.rotation = up_axis_rotation(a, legs[a] > 0.0);
  }
  const double stature = figure_stature(skeleton, frames, units.rotation);
  if (!(stature > 0.0) || !std::isfinite(stature)) return units;  // a point-like skeleton: keep 1

  const double raw = kStature / stature;
  double best = raw, best_ratio = INFINITY;
  for (double c : {kUnitMetre, kUnitCentimetre, kUnitMillimetre, kUnitInch, kUnitFoot, kUnitCmuCgspeed}) {
    const double ratio = std::abs(std::log(raw / c));
    if (ratio < best_ratio) {
      best_ratio = ratio;
      best = c;
    }
  }
  units.scale = best_ratio < std::log(kSnapFactor) ? best : raw;
  return units;
}

}  // namespace hypotrack
