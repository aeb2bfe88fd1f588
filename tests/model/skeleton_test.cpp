#include "hypotrack/model/skeleton.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <glm/gtc/matrix_transform.hpp>

#include "hypotrack/io/bvh.hpp"

namespace hypotrack {
namespace {

constexpr double kEps = 1e-12;

void expect_near(const glm::dvec3& a, const glm::dvec3& b, double eps = kEps) {
  EXPECT_NEAR(a.x, b.x, eps);
  EXPECT_NEAR(a.y, b.y, eps);
  EXPECT_NEAR(a.z, b.z, eps);
}

glm::dvec3 position(const glm::dmat4& m) { return glm::dvec3(m[3]); }

Joint make_joint(std::string name, int parent, glm::dvec3 offset, std::vector<Channel> channels, int first) {
  Joint j;
  j.name = std::move(name);
  j.parent = parent;
  j.offset = offset;
  j.channels = std::move(channels);
  j.first_channel = first;
  return j;
}

TEST(Channel, NamesRoundTrip) {
  for (int i = 0; i < 6; ++i) {
    const auto c = static_cast<Channel>(i);
    EXPECT_EQ(parse_channel(channel_name(c)), c);
  }
  EXPECT_EQ(channel_name(Channel::Zrotation), "Zrotation");
  EXPECT_TRUE(is_rotation(Channel::Xrotation));
  EXPECT_FALSE(is_rotation(Channel::Zposition));
  EXPECT_FALSE(parse_channel("Wrotation"));
  EXPECT_FALSE(parse_channel("xrotation"));  // BVH channel names are case-sensitive
}

// Root: translation (1, 2, 3) from position channels and 90° about Z; child one unit up the
// root's Y, rotated 90° about X; End Site one unit along the child's Z.
Skeleton two_joint() {
  Skeleton s;
  s.joints.push_back(make_joint("root", -1, {5, 5, 5},
                                {Channel::Xposition, Channel::Yposition, Channel::Zposition, Channel::Zrotation}, 0));
  s.joints.push_back(make_joint("child", 0, {0, 1, 0}, {Channel::Xrotation}, 4));
  s.joints[1].end_site = glm::dvec3(0, 0, 1);
  s.channel_count = 5;
  return s;
}

TEST(ForwardKinematics, TwoJointsByHand) {
  const auto s = two_joint();
  const std::vector<double> frame = {1, 2, 3, 90, 90};
  std::vector<glm::dmat4> world(2);
  forward_kinematics(s, frame, world);
  // Position channels replace OFFSET (5, 5, 5) for the root.
  expect_near(position(world[0]), {1, 2, 3});
  // Rz(90)·(0, 1, 0) = (-1, 0, 0).
  expect_near(position(world[1]), {0, 2, 3});
  // Rz(90)·Rx(90)·(0, 0, 1) = Rz(90)·(0, -1, 0) = (1, 0, 0).
  expect_near(glm::dvec3(world[1] * glm::dvec4(*s.joints[1].end_site, 1.0)), {1, 2, 3});
}

TEST(ForwardKinematics, PartialPositionChannelsKeepOtherOffsetComponents) {
  Skeleton s;
  s.joints.push_back(make_joint("root", -1, {5, 6, 7}, {Channel::Yposition}, 0));
  s.channel_count = 1;
  std::vector<glm::dmat4> world(1);
  forward_kinematics(s, std::vector<double>{-1.0}, world);
  expect_near(position(world[0]), {5, -1, 7});
}

TEST(ForwardKinematics, ChannelOrderMatters) {
  // Exact quarter turns: Rx(90)·Ry(90)·x̂ = ŷ while Ry(90)·Rx(90)·x̂ = -ẑ.
  Joint xy = make_joint("j", -1, {0, 0, 0}, {Channel::Xrotation, Channel::Yrotation}, 0);
  Joint yx = make_joint("j", -1, {0, 0, 0}, {Channel::Yrotation, Channel::Xrotation}, 0);
  const std::vector<double> frame = {90, 90};
  expect_near(glm::dvec3(local_transform(xy, frame) * glm::dvec4(1, 0, 0, 0)), {0, 1, 0});
  expect_near(glm::dvec3(local_transform(yx, frame) * glm::dvec4(1, 0, 0, 0)), {0, 0, -1});

  // ZYX against XYZ with general angles, each against the product written out with glm.
  Joint zyx = make_joint("j", -1, {0, 0, 0}, {Channel::Zrotation, Channel::Yrotation, Channel::Xrotation}, 0);
  Joint xyz = make_joint("j", -1, {0, 0, 0}, {Channel::Xrotation, Channel::Yrotation, Channel::Zrotation}, 0);
  const double z = 30, y = 45, x = 60;
  auto rot = [](double deg, glm::dvec3 axis) { return glm::rotate(glm::dmat4(1.0), glm::radians(deg), axis); };
  const glm::dmat4 rx = rot(x, {1, 0, 0}), ry = rot(y, {0, 1, 0}), rz = rot(z, {0, 0, 1});
  const auto m_zyx = local_transform(zyx, std::vector<double>{z, y, x});
  const auto m_xyz = local_transform(xyz, std::vector<double>{x, y, z});
  const glm::dvec4 v(0.3, -0.5, 0.8, 0.0);
  expect_near(glm::dvec3(m_zyx * v), glm::dvec3(rz * ry * rx * v));
  expect_near(glm::dvec3(m_xyz * v), glm::dvec3(rx * ry * rz * v));
  EXPECT_GT(glm::length(glm::dvec3(m_zyx * v) - glm::dvec3(m_xyz * v)), 0.1);
}

TEST(ForwardKinematics, TranslationComesBeforeRotation) {
  // Whatever the listed order, the joint's origin is the translation (not rotated by its own rotation).
  Joint j = make_joint("j", -1, {0, 0, 0}, {Channel::Zrotation, Channel::Xposition}, 0);
  const auto m = local_transform(j, std::vector<double>{90, 2});
  expect_near(position(m), {2, 0, 0});
}

TEST(ForwardKinematics, RejectsShortFrames) {
  const auto s = two_joint();
  std::vector<glm::dmat4> world(2);
  EXPECT_THROW(forward_kinematics(s, std::vector<double>(4, 0.0), world), std::invalid_argument);
  std::vector<glm::dmat4> wrong(1);
  EXPECT_THROW(forward_kinematics(s, std::vector<double>(5, 0.0), wrong), std::invalid_argument);
}

TEST(ForwardKinematics, MetricAppliesScaleAndUpAxis) {
  auto s = two_joint();
  s.units.scale = 0.01;
  s.units.rotation = up_axis_rotation(2);  // file Z up
  const std::vector<double> frame = {1, 2, 3, 90, 90};
  std::vector<glm::dmat4> file(2), metric(2);
  forward_kinematics(s, frame, file);
  forward_kinematics_metric(s, frame, metric);
  for (int j = 0; j < 2; ++j) {
    expect_near(position(metric[j]), 0.01 * (s.units.rotation * position(file[j])));
    // Rigid: the rotation part stays orthonormal, with unit scale.
    const glm::dmat3 r(metric[j]);
    const glm::dmat3 rtr = glm::transpose(r) * r;
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) EXPECT_NEAR(rtr[a][b], a == b ? 1.0 : 0.0, kEps);
  }
  // File (0, 2, 3) in cm, Z up → (0, 0.03, -0.02) m, Y up.
  expect_near(position(metric[1]), {0, 0.03, -0.02});
  // A child offset expressed as scale·rotation·offset lands where FK puts the End Site.
  const glm::dvec3 site = glm::dvec3(metric[1] * glm::dvec4(0.01 * (s.units.rotation * *s.joints[1].end_site), 1.0));
  expect_near(site, 0.01 * (s.units.rotation * glm::dvec3(file[1] * glm::dvec4(*s.joints[1].end_site, 1.0))));
}

TEST(Skeleton, FindAndChildren) {
  Skeleton s;
  s.joints.push_back(make_joint("hips", -1, {}, {}, 0));
  s.joints.push_back(make_joint("l", 0, {}, {}, 0));
  s.joints.push_back(make_joint("l2", 1, {}, {}, 0));
  s.joints.push_back(make_joint("r", 0, {}, {}, 0));
  EXPECT_EQ(s.find("l2"), 2);
  EXPECT_EQ(s.find("nope"), -1);
  EXPECT_EQ(s.children(0), (std::vector<int>{1, 3}));
  EXPECT_TRUE(s.children(2).empty());
}

TEST(UnitFrame, UpAxisRotationsAreProperAndMapTheAxisUp) {
  for (int axis = 0; axis < 3; ++axis)
    for (bool negative : {false, true}) {
      const auto r = up_axis_rotation(axis, negative);
      glm::dvec3 e(0.0);
      e[axis] = negative ? -1.0 : 1.0;
      expect_near(r * e, {0, 1, 0});
      EXPECT_NEAR(glm::determinant(r), 1.0, kEps);
      UnitFrame u;
      u.rotation = r;
      EXPECT_EQ(up_axis_name(u), std::string(negative ? "-" : "") + "xyz"[axis]);
    }
  EXPECT_THROW(up_axis_rotation(3), std::invalid_argument);
}

// A stick figure whose joints span `extent` metres along up (1.5 m: the adult detect_unit_frame
// expects), Y-up, then expressed in the file axes and units asked for.
Skeleton stick_figure(double metres_per_unit, const glm::dmat3& file_from_y_up, double extent = 1.5) {
  const double k = extent / 1.7 / metres_per_unit;
  auto off = [&](double x, double y, double z) { return file_from_y_up * (k * glm::dvec3(x, y, z)); };
  Skeleton s;
  s.joints.push_back(make_joint("Hips", -1, off(0, 0.9, 0),
                                {Channel::Xposition, Channel::Yposition, Channel::Zposition, Channel::Zrotation,
                                 Channel::Yrotation, Channel::Xrotation}, 0));
  int c = 6;
  auto add = [&](std::string name, int parent, glm::dvec3 o) {
    s.joints.push_back(make_joint(std::move(name), parent, o, {Channel::Zrotation, Channel::Xrotation}, c));
    c += 2;
    return static_cast<int>(s.joints.size()) - 1;
  };
  for (double side : {1.0, -1.0}) {
    const int up = add(side > 0 ? "LeftUpLeg" : "RightUpLeg", 0, off(side * 0.1, -0.05, 0));
    const int knee = add(side > 0 ? "LeftLeg" : "RightLeg", up, off(0, -0.42, 0));
    const int foot = add(side > 0 ? "LeftFoot" : "RightFoot", knee, off(0, -0.41, 0));
    const int toe = add(side > 0 ? "LeftToeBase" : "RightToeBase", foot, off(0, -0.02, 0.12));
    s.joints[static_cast<std::size_t>(toe)].end_site = off(0, 0, 0.05);
  }
  const int spine = add("Spine", 0, off(0, 0.25, 0));
  const int neck = add("Neck", spine, off(0, 0.3, 0));
  const int head = add("Head", neck, off(0, 0.1, 0));
  s.joints[static_cast<std::size_t>(head)].end_site = off(0, 0.15, 0);
  for (double side : {1.0, -1.0}) {
    const int arm = add(side > 0 ? "LeftArm" : "RightArm", neck, off(side * 0.2, -0.05, 0));
    const int fore = add(side > 0 ? "LeftForeArm" : "RightForeArm", arm, off(side * 0.3, 0, 0));
    s.joints[static_cast<std::size_t>(fore)].end_site = off(side * 0.25, 0, 0);
  }
  s.channel_count = c;
  return s;
}

TEST(UnitFrame, DetectsUnitsAndUpAxisOfTheRestPose) {
  struct Case {
    double unit;
    int up;
    bool negative;
  };
  for (const Case& c : {Case{kUnitMetre, 1, false}, Case{kUnitCentimetre, 2, false}, Case{kUnitInch, 1, false},
                        Case{kUnitCmuCgspeed, 2, false}, Case{kUnitMillimetre, 0, true}, Case{kUnitFoot, 1, true}}) {
    const auto to_y_up = up_axis_rotation(c.up, c.negative);
    const auto s = stick_figure(c.unit, glm::transpose(to_y_up));
    const auto u = detect_unit_frame(s);
    EXPECT_DOUBLE_EQ(u.scale, c.unit) << "unit " << c.unit;
    expect_near(u.rotation * glm::transpose(to_y_up) * glm::dvec3(0, 1, 0), {0, 1, 0});
  }
}

TEST(UnitFrame, KeepsTheEstimateWhenNoUnitIsClose) {
  // Units of 0.15 m: no common factor within 1.5× of it.
  const auto u = detect_unit_frame(stick_figure(0.15, glm::dmat3(1.0)));
  EXPECT_NEAR(u.scale, 0.15, 1e-12);
  // A child in metres (joints spanning 1.05 m) still snaps to metres; a giant does not.
  EXPECT_DOUBLE_EQ(detect_unit_frame(stick_figure(1.0, glm::dmat3(1.0), 1.05)).scale, 1.0);
  EXPECT_NEAR(detect_unit_frame(stick_figure(1.0, glm::dmat3(1.0), 3.0)).scale, 0.5, 1e-12);
}

TEST(UnitFrame, PosedFramesOverrideADegenerateRestPose) {
  // The figure's legs written pointing up (+Y) at rest, turned down by a root rotation in every frame.
  auto s = stick_figure(kUnitCentimetre, up_axis_rotation(1, true));  // upside down at rest
  EXPECT_EQ(up_axis_name(detect_unit_frame(s)), "-y");
  std::vector<double> frames(static_cast<std::size_t>(s.channel_count) * 3, 0.0);
  for (int k = 0; k < 3; ++k) frames[static_cast<std::size_t>(k * s.channel_count) + 5] = 180.0;  // Xrotation
  const auto u = detect_unit_frame(s, frames);
  EXPECT_EQ(up_axis_name(u), "y");
  EXPECT_DOUBLE_EQ(u.scale, kUnitCentimetre);
}

// ---- the shared CMU files ------------------------------------------------------------------

std::filesystem::path shared_mocap(const char* name) {
  return std::filesystem::path(HYPOTRACK_SHARED_DATA) / "mocap" / "cmu" / name;
}

struct SharedCase {
  const char* file;
  double scale;               // the unit factor detect_unit_frame must find
  double hips_lo, hips_hi;    // median pelvis height above the lowest joint, metres
};

void PrintTo(const SharedCase& c, std::ostream* os) { *os << c.file; }

class SharedFile : public testing::TestWithParam<SharedCase> {
protected:
  void SetUp() override {
    path_ = shared_mocap(GetParam().file);
    if (!std::filesystem::exists(path_)) GTEST_SKIP() << path_ << " missing";
  }
  std::filesystem::path path_;
};

// Every bone keeps its length in every frame; joints carrying position channels (the root's
// global motion) are left aside. End Sites are bones too.
TEST_P(SharedFile, BoneLengthsAreConstantInEveryFrame) {
  const auto bvh = read_bvh(path_);
  const auto& s = bvh.skeleton;
  std::vector<glm::dmat4> world(s.joints.size());
  double worst = 0.0;
  int bones = 0;
  for (int k = 0; k < bvh.motion.frame_count; ++k) {
    forward_kinematics(s, bvh.motion.frame(k), world);
    for (std::size_t j = 0; j < s.joints.size(); ++j) {
      const auto& joint = s.joints[j];
      auto check = [&](const glm::dvec3& from, const glm::dvec3& to, const glm::dvec3& offset) {
        const double measured = glm::length(to - from), expected = glm::length(offset);
        if (expected == 0.0) {
          EXPECT_LT(measured, 1e-9);
        } else {
          worst = std::max(worst, std::abs(measured - expected) / expected);
        }
        if (k == 0) ++bones;
      };
      if (joint.parent >= 0 && !s.has_position_channels(static_cast<int>(j)))
        check(position(world[static_cast<std::size_t>(joint.parent)]), position(world[j]), joint.offset);
      if (joint.end_site)
        check(position(world[j]), glm::dvec3(world[j] * glm::dvec4(*joint.end_site, 1.0)), *joint.end_site);
    }
  }
  EXPECT_LT(worst, 1e-6) << bones << " bones";
  EXPECT_GE(bones, static_cast<int>(s.joints.size()) - 1);
}

// Units and up axis as detected on import: the file's unit, Y up, hips where a person's are.
TEST_P(SharedFile, DetectsUnitsAndYUp) {
  const auto bvh = read_bvh(path_);
  const auto& s = bvh.skeleton;
  EXPECT_DOUBLE_EQ(s.units.scale, GetParam().scale);
  EXPECT_EQ(up_axis_name(s.units), "y");
  // The pelvis is the root, except in CC_Base where the root is a floor-level handle.
  const auto pelvis = static_cast<std::size_t>(std::max(0, s.find("CC_Base_Hip")));
  std::vector<glm::dmat4> world(s.joints.size());
  std::vector<double> hips;
  for (int k = 0; k < bvh.motion.frame_count; ++k) {
    forward_kinematics_metric(s, bvh.motion.frame(k), world);
    double lo = INFINITY;
    for (const auto& m : world) lo = std::min(lo, m[3].y);
    hips.push_back(world[pelvis][3].y - lo);
  }
  std::nth_element(hips.begin(), hips.begin() + static_cast<std::ptrdiff_t>(hips.size() / 2), hips.end());
  const double median_hips = hips[hips.size() / 2];
  EXPECT_GT(median_hips, GetParam().hips_lo);
  EXPECT_LT(median_hips, GetParam().hips_hi);
}

// The salsa file is in metres but its figure is small (thigh + shin 0.64 m, pelvis 0.6 m up):
// the "scaled" in its name. Snapping keeps metres rather than inflating it to adult size.
INSTANTIATE_TEST_SUITE_P(Cmu, SharedFile,
                         testing::Values(SharedCase{"cmu_131_01_start_walk_stop.bvh", kUnitCmuCgspeed, 0.8, 1.0},
                                         SharedCase{"cmu_01_01_forward_jumps.bvh", kUnitCmuCgspeed, 0.8, 1.0},
                                         SharedCase{"cmu_60_12_salsa_lead_scaled.bvh", kUnitMetre, 0.5, 0.7},
                                         SharedCase{"cmu_02_01_walk_iclone.bvh", kUnitCentimetre, 0.85, 1.1}),
                         [](const auto& param_info) {
                           const std::string n(param_info.param.file);  // "cmu_131_01_..." → "131_01"
                           return n.substr(4, n.find('_', n.find('_', 4) + 1) - 4);
                         });

}  // namespace
}  // namespace hypotrack
