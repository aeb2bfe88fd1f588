#include "hypotrack/model/pose.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>
#include <iostream>
#include <map>
#include <random>
#include <set>

#include "hypotrack/io/bvh.hpp"
#include "hypotrack/model/body_model.hpp"
#include "hypotrack/util/error.hpp"

namespace hypotrack {
namespace {

namespace fs = std::filesystem;

const BvhFile& sample(const std::string& file) {
  static std::map<std::string, BvhFile> cache;
  auto it = cache.find(file);
  if (it == cache.end()) it = cache.emplace(file, read_bvh(fs::path(HYPOTRACK_DATA_DIR) / "mocap" / file)).first;
  return it->second;
}

constexpr const char* kFiles[] = {"cmu_01_01_forward_jumps.bvh", "cmu_131_01_start_walk_stop.bvh",
                                  "cmu_60_12_salsa_lead_scaled.bvh", "cmu_02_01_walk_iclone.bvh"};

glm::dmat3 joint_rotation(const Joint& joint, std::span<const double> frame) {
  return glm::dmat3(local_transform(joint, frame));
}

// Angle in degrees of the rotation taking b to a.
double angle_between(const glm::dmat3& a, const glm::dmat3& b) {
  const glm::dmat3 d = glm::transpose(b) * a;
  return glm::degrees(std::acos(std::clamp((d[0][0] + d[1][1] + d[2][2] - 1.0) / 2.0, -1.0, 1.0)));
}

double rotation_distance(const glm::dmat3& a, const glm::dmat3& b) {
  double worst = 0.0;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) worst = std::max(worst, std::abs(a[i][j] - b[i][j]));
  return worst;
}

TEST(WrapIntoLimits, AnglesAreComparedWithTheirLimitsModulo360) {
  EXPECT_NEAR(wrap_into_limits(179.69046, -240.0, -120.0), -180.30954, 1e-9);   // a CC_Base right thigh
  EXPECT_NEAR(wrap_into_limits(-179.69, 120.0, 240.0), 180.31, 1e-9);
  EXPECT_EQ(wrap_into_limits(180.0, -180.0, 180.0), 180.0);     // inside stays as it is
  EXPECT_EQ(wrap_into_limits(-180.0, -180.0, 180.0), -180.0);
  EXPECT_EQ(wrap_into_limits(190.0, -180.0, 180.0), -170.0);
  EXPECT_EQ(wrap_into_limits(-190.0, -180.0, 180.0), 170.0);
  EXPECT_EQ(wrap_into_limits(710.0, -180.0, 180.0), -10.0);     // two turns
  EXPECT_EQ(wrap_into_limits(-900.0, 0.0, 360.0), 180.0);
  EXPECT_EQ(wrap_into_limits(100.0, 120.0, 240.0), 100.0);      // no turn lands inside: left to refuse or clamp
  EXPECT_EQ(wrap_into_limits(-90.0, -10.0, 160.0), -90.0);
  EXPECT_TRUE(std::isnan(wrap_into_limits(NAN, -180.0, 180.0)));
  EXPECT_EQ(wrap_into_limits(1e29, -180.0, 180.0), 1e29);       // no wrapping of noise
}

TEST(WrapIntoLimits, FromFrameWrapsAnglesButNotTranslations) {
  const auto& bvh = sample("cmu_02_01_walk_iclone.bvh");
  const PoseSpace space = roberts22_pose_space(bvh.skeleton, bvh.motion.frame(0));
  std::vector<double> frame(bvh.motion.frame(0).begin(), bvh.motion.frame(0).end()), before(22), after(22);
  space.from_frame(frame, before);
  ASSERT_EQ(space.limit_penalty(before), 0.0);
  // Every limited angle written a turn up, past its upper limit, and the root moved by 360 file
  // units; the root's rotations have no limits and are read as written.
  const auto limited = [](const Dof& d) { return d.upper - d.lower < 360.0; };
  for (const Dof& d : space.dofs)
    if (!d.hinge && (limited(d) || !d.angular)) frame[static_cast<std::size_t>(d.channel)] += 360.0;
  space.from_frame(frame, after);
  for (std::size_t i = 0; i < 22; ++i) {
    const Dof& d = space.dofs[i];
    EXPECT_EQ(d.angular, !d.name.ends_with("position")) << d.name;
    EXPECT_NEAR(after[i], before[i] + (d.angular ? 0.0 : 360.0), 1e-9) << d.name;
  }
  EXPECT_EQ(space.limit_penalty(after), 0.0);
}

TEST(LimitPenalty, QuadraticRampOutsideTheLimits) {
  PoseSpace space;
  space.dofs = {Dof{"a", 0, -10.0, 20.0, std::nullopt}, Dof{"b", 1, 0.0, 1.0, std::nullopt}, Dof{"c", 2, -1e30, 1e30, std::nullopt}};
  space.base = {0, 0, 0};
  EXPECT_EQ(space.limit_penalty(std::vector<double>{0, 0.5, 1e6}), 0.0);
  EXPECT_EQ(space.limit_penalty(std::vector<double>{-10, 1, -1e6}), 0.0);   // limits themselves are inside
  EXPECT_EQ(space.limit_penalty(std::vector<double>{-15, 0.5, 0}), 25.0);
  EXPECT_EQ(space.limit_penalty(std::vector<double>{30, 0.5, 0}), 100.0);
  EXPECT_EQ(space.limit_penalty(std::vector<double>{30, -2, 0}), 104.0);
  EXPECT_EQ(space.limit_penalty(std::vector<double>{21, 3, 0}), 5.0);
  EXPECT_THROW(space.limit_penalty(std::vector<double>{0, 0}), std::invalid_argument);
}

TEST(FullPoseSpace, EveryChannelRoundTrips) {
  const auto& bvh = sample(kFiles[0]);
  const auto base = bvh.motion.frame(0);
  const PoseSpace space = full_pose_space(bvh.skeleton, base);
  ASSERT_EQ(space.size(), bvh.skeleton.channel_count);
  EXPECT_EQ(space.dofs[0].name, "Hips.Xposition");
  EXPECT_EQ(space.dofs[3].name, "Hips.Zrotation");
  EXPECT_EQ(space.dofs[3].lower, -180.0);
  EXPECT_LT(space.dofs[0].lower, -1e20);
  std::vector<double> params(static_cast<std::size_t>(space.size())), frame(base.size());
  const auto f = bvh.motion.frame(500);
  space.from_frame(f, params);
  space.to_frame(params, frame);
  EXPECT_TRUE(std::equal(frame.begin(), frame.end(), f.begin()));
}

// Every rotation order: a hinge angle written into Euler channels composes back to the rotation
// about the hinge axis (checked through the skeleton's own local_transform), and reads back.
TEST(Hinge, EulerChannelsReproduceTheAxisRotationForEveryOrder) {
  const std::array<std::array<Channel, 3>, 6> orders = {{
      {Channel::Xrotation, Channel::Yrotation, Channel::Zrotation},
      {Channel::Xrotation, Channel::Zrotation, Channel::Yrotation},
      {Channel::Yrotation, Channel::Xrotation, Channel::Zrotation},
      {Channel::Yrotation, Channel::Zrotation, Channel::Xrotation},
      {Channel::Zrotation, Channel::Xrotation, Channel::Yrotation},
      {Channel::Zrotation, Channel::Yrotation, Channel::Xrotation},
  }};
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (const auto& order : orders) {
    Joint joint;
    joint.name = "elbow";
    joint.channels = {Channel::Xposition, order[0], order[1], order[2]};
    joint.first_channel = 1;   // a channel before the joint's own
    Hinge h;
    h.axis = glm::normalize(glm::dvec3(u(rng), u(rng), u(rng)));
    for (int n = 0; n < 3; ++n) {
      h.channels[static_cast<std::size_t>(n)] = 2 + n;
      h.axes[static_cast<std::size_t>(n)] = static_cast<int>(order[static_cast<std::size_t>(n)]) - 3;
    }
    PoseSpace space;
    space.dofs = {Dof{"elbow.hinge", -1, -10, 160, h}};
    space.base = {9.0, 4.0, 11.0, 12.0, 13.0};
    for (double deg : {-170.0, -37.5, 0.0, 1e-3, 64.0, 119.0, 179.0}) {
      std::vector<double> frame(5), back(1);
      space.to_frame(std::vector<double>{deg}, frame);
      EXPECT_EQ(frame[0], 9.0);
      EXPECT_EQ(frame[1], 4.0);   // channels not driven keep the base
      const glm::dmat3 want(glm::angleAxis(glm::radians(deg), h.axis));
      EXPECT_LT(rotation_distance(joint_rotation(joint, frame), want), 1e-12) << deg;
      space.from_frame(frame, back);
      EXPECT_NEAR(back[0], deg, 1e-9);
    }
  }
}

// The CMU elbows and knees of the cgspeed and 3dsMax conversions are exact hinges (to the file's
// 4 decimals); the Second Life and CC_Base retargets add a few degrees of other motion at the
// knee and elbow, which a one-DOF hinge leaves out.
struct HingeSample {
  const char* file;
  double max_hinge_residual_deg;
};
constexpr HingeSample kHingeSamples[] = {
    {"cmu_01_01_forward_jumps.bvh", 1e-3},
    {"cmu_131_01_start_walk_stop.bvh", 1e-3},
    {"cmu_60_12_salsa_lead_scaled.bvh", 3.0},
    {"cmu_02_01_walk_iclone.bvh", 3.0},
};

class Roberts22 : public ::testing::TestWithParam<HingeSample> {};

TEST_P(Roberts22, TwentyTwoDofsOfTheRightKinds) {
  const auto& bvh = sample(GetParam().file);
  const PoseSpace space = roberts22_pose_space(bvh.skeleton, bvh.motion.frame(0));
  ASSERT_EQ(space.size(), 22);
  int translations = 0, rotation_channels = 0, hinges = 0;
  std::set<std::string> names;
  for (const auto& d : space.dofs) {
    names.insert(d.name);
    if (d.hinge) {
      ++hinges;
      EXPECT_EQ(d.channel, -1);
      EXPECT_NEAR(glm::length(d.hinge->axis), 1.0, 1e-12);
    } else if (d.name.ends_with("position")) {
      ++translations;
    } else {
      ++rotation_channels;
    }
  }
  EXPECT_EQ(names.size(), 22u);
  EXPECT_EQ(translations, 3);
  EXPECT_EQ(hinges, 4);                   // elbows and knees
  EXPECT_EQ(rotation_channels, 3 + 12);   // torso, and 3 per shoulder and hip
  // The translations are the root's.
  const Joint& root = bvh.skeleton.joints[0];
  for (int i = 0; i < 3; ++i) EXPECT_EQ(space.dofs[static_cast<std::size_t>(i)].name.rfind(root.name + ".", 0), 0u);
}

TEST_P(Roberts22, FrameRoundTripRestoresTheDrivenChannels) {
  const auto& bvh = sample(GetParam().file);
  const int frames = bvh.motion.frame_count;
  const PoseSpace space = roberts22_pose_space(bvh.skeleton, bvh.motion.frame(0));
  std::vector<double> params(22), frame(static_cast<std::size_t>(bvh.skeleton.channel_count)), again(22);
  double worst = 0.0;
  for (int k = 0; k < frames; k += std::max(1, frames / 40)) {
    const auto f = bvh.motion.frame(k);
    space.from_frame(f, params);
    space.to_frame(params, frame);
    std::set<int> driven;
    for (const auto& d : space.dofs) {
      if (!d.hinge) {
        EXPECT_EQ(frame[static_cast<std::size_t>(d.channel)], f[static_cast<std::size_t>(d.channel)]) << d.name;
        driven.insert(d.channel);
        continue;
      }
      // The joint rotation comes back (up to what a hinge leaves out), though its Euler angles
      // may be written differently.
      const int j = bvh.skeleton.find(d.name.substr(0, d.name.size() - std::string(".hinge").size()));
      ASSERT_GE(j, 0) << d.name;
      const Joint& joint = bvh.skeleton.joints[static_cast<std::size_t>(j)];
      const double residual = angle_between(joint_rotation(joint, frame), joint_rotation(joint, f));
      EXPECT_LT(residual, GetParam().max_hinge_residual_deg) << d.name << " frame " << k;
      worst = std::max(worst, residual);
      for (int c : d.hinge->channels) driven.insert(c);
    }
    // Everything else comes from the base frame.
    for (int c = 0; c < bvh.skeleton.channel_count; ++c)
      if (!driven.count(c)) {
        EXPECT_EQ(frame[static_cast<std::size_t>(c)], space.base[static_cast<std::size_t>(c)]);
      }
    space.from_frame(frame, again);
    for (std::size_t i = 0; i < 22; ++i) EXPECT_NEAR(again[i], params[i], 1e-9) << space.dofs[i].name;
  }
  std::cout << GetParam().file << ": largest hinge residual " << worst << " degrees\n";
}

// The anatomical limits hold the real motion: flexion comes out positive (a wrong hinge sign
// would put every bent knee outside [-10, 160]) and the shoulder and hip ranges contain what the
// performers did.
TEST_P(Roberts22, LimitsHoldTheRealMotion) {
  const auto& bvh = sample(GetParam().file);
  const int frames = bvh.motion.frame_count;
  const PoseSpace space = roberts22_pose_space(bvh.skeleton, bvh.motion.frame(0));
  std::vector<double> params(22);
  int inside = 0;
  double max_flexion = 0.0;
  for (int k = 0; k < frames; ++k) {
    space.from_frame(bvh.motion.frame(k), params);
    if (space.limit_penalty(params) == 0.0) ++inside;
    for (std::size_t i = 0; i < 22; ++i)
      if (space.dofs[i].hinge) max_flexion = std::max(max_flexion, params[i]);
  }
  EXPECT_GE(inside, frames * 99 / 100);
  std::cout << GetParam().file << ": " << inside << " of " << frames << " frames inside the limits, largest flexion "
            << max_flexion << " degrees\n";
  EXPECT_GT(max_flexion, 40.0);   // every sample bends an elbow or knee well past 40 degrees
  // A hyper-extended knee is penalised quadratically.
  for (std::size_t i = 0; i < 22; ++i) {
    if (!space.dofs[i].hinge) continue;
    std::vector<double> p(22);
    space.from_frame(bvh.motion.frame(0), p);
    const double base_penalty = space.limit_penalty(p);
    p[i] = space.dofs[i].lower - 3.0;
    EXPECT_NEAR(space.limit_penalty(p) - base_penalty, 9.0, 1e-9);
  }
}

// With a root pivot the translation DOFs are the pivot's position (file units): a root rotation
// leaves that point of the torso where it was, and frames still round-trip.
TEST_P(Roberts22, RootPivotStaysPutUnderRootRotations) {
  const auto& bvh = sample(GetParam().file);
  const BodyModel body = build_body_model(bvh.skeleton);
  const int torso = body.find("torso");
  ASSERT_GE(torso, 0);
  PoseSpace space = roberts22_pose_space(bvh.skeleton, bvh.motion.frame(0));
  set_root_pivot(space, bvh.skeleton, body, torso, 0.5, bvh.motion.frame(0));
  const double length = body.parts[static_cast<std::size_t>(torso)].primitive.length;
  const auto pivot_world = [&](std::span<const double> frame) {
    std::vector<glm::dmat4> parts(body.parts.size());
    body.part_transforms(bvh.skeleton, frame, parts);
    return glm::dvec3(parts[static_cast<std::size_t>(torso)] * glm::dvec4(0.0, 0.0, 0.5 * length, 1.0));
  };
  const int frames = bvh.motion.frame_count;
  std::vector<double> params(22), frame(static_cast<std::size_t>(bvh.skeleton.channel_count)), again(22);
  for (int k = 0; k < frames; k += std::max(1, frames / 10)) {
    space.from_frame(bvh.motion.frame(k), params);
    space.to_frame(params, frame);
    space.from_frame(frame, again);
    for (std::size_t i = 0; i < 22; ++i) EXPECT_NEAR(again[i], params[i], 1e-9) << space.dofs[i].name;
    // The translation DOFs, in metres and world axes, are the pivot's position.
    const glm::dvec3 at = pivot_world(frame);
    const glm::dvec3 dofs = bvh.skeleton.units.scale * (bvh.skeleton.units.rotation * glm::dvec3(params[0], params[1], params[2]));
    EXPECT_LT(glm::length(dofs - at), 1e-9) << "frame " << k;
    for (std::size_t r = 3; r < 6; ++r) {   // the root's three rotations
      std::vector<double> turned = params;
      turned[r] += 10.0;
      space.to_frame(turned, frame);
      EXPECT_LT(glm::length(pivot_world(frame) - at), 1e-9) << space.dofs[r].name << " frame " << k;
    }
  }
  // Without the pivot the same turn moves that point by centimetres.
  PoseSpace plain = roberts22_pose_space(bvh.skeleton, bvh.motion.frame(0));
  plain.from_frame(bvh.motion.frame(0), params);
  plain.to_frame(params, frame);
  const glm::dvec3 before = pivot_world(frame);
  params[3] += 10.0;
  plain.to_frame(params, frame);
  EXPECT_GT(glm::length(pivot_world(frame) - before), 0.02);
  EXPECT_THROW(set_root_pivot(space, bvh.skeleton, body, 99, 0.5, bvh.motion.frame(0)), Error);
}

INSTANTIATE_TEST_SUITE_P(Cmu, Roberts22, ::testing::ValuesIn(kHingeSamples), [](const auto& p) {
  std::string name = p.param.file;
  name = name.substr(0, name.find('.'));
  for (auto& c : name)
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  return name;
});

TEST(Roberts22Errors, NeedsAMappingWithTheSpace) {
  BodyModel body;
  body.family = "mine";
  EXPECT_THROW(roberts22_pose_space(body, std::vector<double>{}), Error);
  Skeleton unknown;
  unknown.joints.resize(1);
  unknown.joints[0].name = "root";
  EXPECT_THROW(roberts22_pose_space(unknown, std::vector<double>{}), Error);
}

TEST(PoseSpaceErrors, SizesAreChecked) {
  const auto& bvh = sample(kFiles[1]);
  const PoseSpace space = roberts22_pose_space(bvh.skeleton, bvh.motion.frame(0));
  std::vector<double> params(21), frame(static_cast<std::size_t>(bvh.skeleton.channel_count));
  EXPECT_THROW(space.to_frame(params, frame), std::invalid_argument);
  EXPECT_THROW(space.from_frame(frame, params), std::invalid_argument);
  EXPECT_THROW(full_pose_space(bvh.skeleton, params), std::invalid_argument);
}

}  // namespace
}  // namespace hypotrack

namespace hypotrack {
namespace {

bool is_ancestor(const Skeleton& s, int ancestor, int joint) {
  for (int j = joint; j >= 0; j = s.joints[static_cast<std::size_t>(j)].parent)
    if (j == ancestor) return true;
  return false;
}

// The whole figure moved by a turn about the vertical and a shift: every joint lands where the
// motion takes it, for files in other units and axes (the CC_Base walk is Z up, in centimetres).
TEST(MoveFigure, MovesEveryJointByTheWorldsRigidMotion) {
  const glm::dmat4 motion = glm::translate(glm::dmat4(1.0), glm::dvec3(0.4, -0.1, 2.0)) *
                            glm::rotate(glm::dmat4(1.0), glm::radians(70.0), glm::dvec3(0.0, 1.0, 0.0));
  for (const char* file : kFiles) {
    const BvhFile& bvh = sample(file);
    const auto f = bvh.motion.frame(std::min(100, bvh.motion.frame_count - 1));
    std::vector<double> frame(f.begin(), f.end());
    const int root = root_joint(roberts22_pose_space(bvh.skeleton, frame), bvh.skeleton);
    std::vector<glm::dmat4> before(bvh.skeleton.joints.size()), after(bvh.skeleton.joints.size());
    forward_kinematics_metric(bvh.skeleton, frame, before);
    move_figure(bvh.skeleton, root, motion, frame);
    forward_kinematics_metric(bvh.skeleton, frame, after);
    for (std::size_t j = 0; j < before.size(); ++j) {
      if (!is_ancestor(bvh.skeleton, root, static_cast<int>(j))) continue;
      const glm::dvec3 want(motion * before[j][3]);
      EXPECT_LT(glm::length(glm::dvec3(after[j][3]) - want), 1e-9) << file << " " << bvh.skeleton.joints[j].name;
    }
  }
  // A joint without position channels cannot carry the figure.
  const BvhFile& jumps = sample(kFiles[0]);
  std::vector<double> frame(jumps.motion.frame(0).begin(), jumps.motion.frame(0).end());
  EXPECT_THROW(move_figure(jumps.skeleton, 1, motion, frame), Error);
}

}  // namespace
}  // namespace hypotrack
