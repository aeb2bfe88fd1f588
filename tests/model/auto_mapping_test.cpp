#include "hypotrack/model/auto_mapping.hpp"

#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "hypotrack/io/bvh.hpp"
#include "hypotrack/model/body_model.hpp"
#include "hypotrack/model/pose.hpp"
#include "hypotrack/util/error.hpp"

namespace hypotrack {
namespace {

namespace fs = std::filesystem;

const BvhFile& bvh(const fs::path& file) {
  static std::map<fs::path, BvhFile> cache;
  auto it = cache.find(file);
  if (it == cache.end()) it = cache.emplace(file, read_bvh(file)).first;
  return it->second;
}

std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream out;
  out << in.rdbuf();
  return out.str();
}

int marker(std::string_view name) {
  const auto names = humaneva_marker_names();
  return static_cast<int>(std::find(names.begin(), names.end(), name) - names.begin());
}

const std::string& bone_name(const Skeleton& s, const BodyModel& b, std::string_view part) {
  return s.joints.at(static_cast<std::size_t>(b.parts.at(static_cast<std::size_t>(b.find(part))).bone)).name;
}

// The four committed CMU conversions: the automatic mapping, run although a built-in one fits,
// finds the built-in mapping's joints, DOFs and (nearly) hinge axes.
class OnBuiltInFamily : public ::testing::TestWithParam<const char*> {};

TEST_P(OnBuiltInFamily, FindsTheBuiltInJoints) {
  const BvhFile& b = bvh(fs::path(HYPOTRACK_DATA_DIR) / "mocap" / GetParam());
  const Skeleton& s = b.skeleton;
  EXPECT_TRUE(s.auto_mapping.empty()) << "a built-in family keeps no automatic mapping";
  const BodyModel builtin = build_body_model(s);
  const BodyModel automatic = parse_body_mapping(s, auto_body_mapping(s, b.motion.values), "auto");
  EXPECT_EQ(automatic.family, "auto");
  for (std::string_view part : {"pelvis", "head", "left_upper_arm", "right_upper_arm", "left_lower_arm", "right_lower_arm",
                                "left_hand", "right_hand", "left_upper_leg", "right_upper_leg", "left_lower_leg",
                                "right_lower_leg", "left_foot", "right_foot"})
    EXPECT_EQ(bone_name(s, automatic, part), bone_name(s, builtin, part)) << part;

  // Markers: the same joints; the head top at the end of a head sized by the figure's length.
  for (int f : {0, b.motion.frame_count / 2, b.motion.frame_count - 1}) {
    const auto a = humaneva_markers(s, automatic, b.motion.frame(f));
    const auto c = humaneva_markers(s, builtin, b.motion.frame(f));
    for (std::size_t m = 0; m < a.size(); ++m)
      EXPECT_LT(glm::length(a[m] - c[m]), m == static_cast<std::size_t>(marker("head_top")) ? 0.07 : 1e-9)
          << humaneva_marker_names()[m] << " at frame " << f;
  }

  ASSERT_EQ(automatic.roberts22.size(), 22u);
  for (std::size_t d = 0; d < 22; ++d) {
    const Dof &x = automatic.roberts22[d], &y = builtin.roberts22[d];
    EXPECT_EQ(x.name, y.name);
    EXPECT_EQ(x.channel, y.channel);
    if (x.hinge && y.hinge) {
      EXPECT_GT(glm::dot(x.hinge->axis, y.hinge->axis), 0.995) << x.name;
      EXPECT_LE(x.lower, -10.0);
      EXPECT_GE(x.upper, 160.0);
    }
    if (x.angular && !x.hinge && d >= 6) {
      EXPECT_LE(x.lower, b.motion.frame(0)[static_cast<std::size_t>(x.channel)]) << x.name;
      EXPECT_GE(x.upper - x.lower, 180.0) << x.name;
      EXPECT_LE(x.upper - x.lower, 360.0) << x.name;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Cmu, OnBuiltInFamily,
                         ::testing::Values("cmu_01_01_forward_jumps.bvh", "cmu_131_01_start_walk_stop.bvh",
                                           "cmu_60_12_salsa_lead_scaled.bvh", "cmu_02_01_walk_iclone.bvh"));

// Names no built-in knows and YAML must quote (Mixamo's "mixamorig:" prefix): the automatic
// mapping serves them, from the whole motion when read from a file, else from the rest pose,
// where the hinges fall back to the geometric axis (the CMU knee axes are that: normal to the
// shin and the forward direction).
TEST(AutoMapping, ServesPrefixedNamesFromTheMotionOrTheRestPose) {
  const fs::path file = fs::path(HYPOTRACK_DATA_DIR) / "mocap" / "cmu_01_01_forward_jumps.bvh";
  const BvhFile& original = bvh(file);
  std::string text = read_text(file);
  for (const char* key : {"ROOT ", "JOINT "})
    for (std::size_t at = text.find(key); at != std::string::npos; at = text.find(key, at + 1)) text.insert(at + std::strlen(key), "mixamorig:");
  BvhFile renamed = parse_bvh(text, "renamed.bvh");
  const Skeleton& s = renamed.skeleton;
  EXPECT_EQ(detect_skeleton_family(s), "auto");
  ASSERT_FALSE(s.auto_mapping.empty());
  const BodyModel from_motion = build_body_model(s), builtin = build_body_model(original.skeleton);
  for (int f : {0, 700}) {
    const auto a = humaneva_markers(s, from_motion, renamed.motion.frame(f));
    const auto c = humaneva_markers(original.skeleton, builtin, original.motion.frame(f));
    for (std::size_t m = 0; m + 1 < a.size(); ++m) EXPECT_LT(glm::length(a[m] - c[m]), 1e-9) << humaneva_marker_names()[m];
  }
  Skeleton in_code = s;
  in_code.auto_mapping.clear();
  const BodyModel from_rest = build_body_model(in_code);
  ASSERT_EQ(from_rest.roberts22.size(), 22u);
  for (std::size_t d : {17u, 21u}) {
    ASSERT_TRUE(from_rest.roberts22[d].hinge && builtin.roberts22[d].hinge) << d;
    EXPECT_GT(glm::dot(from_rest.roberts22[d].hinge->axis, builtin.roberts22[d].hinge->axis), 0.999) << from_rest.roberts22[d].name;
  }
}

// The Bandai Namco dataset (CC BY-NC, read from ../shared only): a family no built-in mapping
// knows, centimetres, bones along X at rest, a static joint_Root above the moving Hips.
class Bandai : public ::testing::TestWithParam<const char*> {
protected:
  void SetUp() override {
    path_ = fs::path(HYPOTRACK_SHARED_DATA) / "mocap" / "bandai" / GetParam();
    if (!fs::exists(path_)) GTEST_SKIP() << path_ << " is absent";
  }
  fs::path path_;
};

TEST_P(Bandai, GetsAPlausibleAutomaticBody) {
  const BvhFile& b = bvh(path_);
  const Skeleton& s = b.skeleton;
  EXPECT_EQ(detect_skeleton_family(s), "auto");
  EXPECT_FALSE(s.auto_mapping.empty());
  const BodyModel body = build_body_model(s);
  EXPECT_EQ(body.family, "auto");
  EXPECT_EQ(bone_name(s, body, "pelvis"), "Hips");
  EXPECT_EQ(bone_name(s, body, "head"), "Head");
  EXPECT_EQ(bone_name(s, body, "left_upper_leg"), "UpperLeg_L");
  EXPECT_EQ(bone_name(s, body, "right_upper_arm"), "UpperArm_R");
  EXPECT_EQ(bone_name(s, body, "left_hand"), "Hand_L");
  EXPECT_EQ(bone_name(s, body, "right_foot"), "Foot_R");

  const auto at = [&](const std::vector<glm::dvec3>& m, std::string_view name) { return m[static_cast<std::size_t>(marker(name))]; };
  for (int f : {0, b.motion.frame_count / 3, b.motion.frame_count - 1}) {
    SCOPED_TRACE("frame " + std::to_string(f));
    const auto m = humaneva_markers(s, body, b.motion.frame(f));
    EXPECT_GT(at(m, "head_top").y, at(m, "neck").y + 0.15);
    EXPECT_GT(at(m, "neck").y, at(m, "pelvis").y + 0.3);
    // Left and right: the hips' and the shoulders' left–right axes agree, and each knee and
    // ankle lies on its own side of the pelvis.
    const glm::dvec3 left = at(m, "left_hip") - at(m, "right_hip");
    EXPECT_GT(glm::dot(glm::normalize(left), glm::normalize(at(m, "left_shoulder") - at(m, "right_shoulder"))), 0.5);
    for (const char* side : {"left", "right"}) {
      const double sign = side[0] == 'l' ? 1.0 : -1.0;
      EXPECT_GT(sign * glm::dot(at(m, std::string(side) + "_hip") - at(m, "pelvis"), left), 0.0) << side;
      EXPECT_GT(sign * glm::dot(at(m, std::string(side) + "_shoulder") - at(m, "neck"), left), 0.0) << side;
    }
    const auto bone = [&](const char* a, const char* z) { return glm::length(at(m, a) - at(m, z)); };
    for (const char* side : {"left_", "right_"}) {
      const std::string x = side;
      EXPECT_NEAR(bone((x + "hip").c_str(), (x + "knee").c_str()), 0.4, 0.08) << x;
      EXPECT_NEAR(bone((x + "knee").c_str(), (x + "ankle").c_str()), 0.4, 0.08) << x;
      EXPECT_NEAR(bone((x + "shoulder").c_str(), (x + "elbow").c_str()), 0.25, 0.06) << x;
      EXPECT_NEAR(bone((x + "elbow").c_str(), (x + "wrist").c_str()), 0.23, 0.06) << x;
    }
  }
  const auto m0 = humaneva_markers(s, body, b.motion.frame(0));
  EXPECT_NEAR(at(m0, "head_top").y - std::min(at(m0, "left_ankle").y, at(m0, "right_ankle").y), 1.5, 0.2);
}

// Roberts' root is the Hips joint that carries the motion, not the static BVH root; its hinges
// flex the knees backward and the elbows towards the shoulders when positive.
TEST_P(Bandai, Roberts22DrivesTheHipsAndFlexesForward) {
  const BvhFile& b = bvh(path_);
  const Skeleton& s = b.skeleton;
  const BodyModel body = build_body_model(s);
  const auto frame0 = b.motion.frame(0);
  PoseSpace space = roberts22_pose_space(body, frame0);
  ASSERT_EQ(space.size(), 22);
  EXPECT_EQ(root_joint(space, s), s.find("Hips"));
  EXPECT_EQ(space.dofs[0].name, "Hips.Xposition");
  EXPECT_EQ(space.dofs[5].name, "Hips.Yrotation");

  // Every frame of the file is inside the limits (an initial pose for track --init-bvh).
  std::vector<double> x(22), frame(frame0.size());
  int outside = 0;
  for (int f = b.motion.frame_count - 1; f >= 0; --f) {
    space.from_frame(b.motion.frame(f), x);
    for (int d = 0; d < 22; ++d) outside += x[d] < space.dofs[d].lower || x[d] > space.dofs[d].upper;
  }
  EXPECT_EQ(outside, 0);
  const auto markers_at = [&](const std::vector<double>& params) {
    space.to_frame(params, frame);
    return humaneva_markers(s, body, frame);
  };
  const auto base = markers_at(x);
  const auto at = [&](const std::vector<glm::dvec3>& m, std::string_view name) { return m[static_cast<std::size_t>(marker(name))]; };
  const glm::dvec3 left = at(base, "left_hip") - at(base, "right_hip");
  const glm::dvec3 forward = glm::normalize(glm::cross(glm::dvec3(left.x, 0.0, left.z), glm::dvec3(0.0, 1.0, 0.0)));
  for (const char* side : {"left", "right"}) {
    const std::string sd = side;
    const auto knee = std::find_if(space.dofs.begin(), space.dofs.end(),
                                   [&](const Dof& d) { return d.name == (sd == "left" ? "LowerLeg_L.hinge" : "LowerLeg_R.hinge"); });
    const auto elbow = std::find_if(space.dofs.begin(), space.dofs.end(),
                                    [&](const Dof& d) { return d.name == (sd == "left" ? "LowerArm_L.hinge" : "LowerArm_R.hinge"); });
    ASSERT_NE(knee, space.dofs.end());
    ASSERT_NE(elbow, space.dofs.end());
    std::vector<double> bent = x;
    bent[static_cast<std::size_t>(knee - space.dofs.begin())] += 40.0;
    bent[static_cast<std::size_t>(elbow - space.dofs.begin())] += 40.0;
    const auto m = markers_at(bent);
    EXPECT_LT(glm::dot(at(m, sd + "_ankle") - at(base, sd + "_ankle"), forward), -0.05) << sd << " ankle moves back";
    EXPECT_LT(glm::length(at(m, sd + "_ankle") - at(m, sd + "_hip")), glm::length(at(base, sd + "_ankle") - at(base, sd + "_hip")));
    EXPECT_LT(glm::length(at(m, sd + "_wrist") - at(m, sd + "_shoulder")),
              glm::length(at(base, sd + "_wrist") - at(base, sd + "_shoulder")));
  }

  // A pivot at the torso's middle: turning the Hips leaves that point, and the static root, in place.
  const int torso = body.find("torso");
  set_root_pivot(space, s, body, torso, 0.5, frame0);
  std::vector<double> p(22);
  space.from_frame(frame0, p);
  const auto pivot_point = [&](const std::vector<double>& params) {
    space.to_frame(params, frame);
    std::vector<glm::dmat4> parts(body.parts.size());
    body.part_transforms(s, frame, parts);
    return glm::dvec3(parts[static_cast<std::size_t>(torso)] *
                      glm::dvec4(0.0, 0.0, 0.5 * body.parts[static_cast<std::size_t>(torso)].primitive.length, 1.0));
  };
  const glm::dvec3 before = pivot_point(p);
  for (int d = 0; d < 3; ++d) EXPECT_NEAR(frame[static_cast<std::size_t>(d)], frame0[static_cast<std::size_t>(d)], 1e-9);
  p[4] += 25.0;
  EXPECT_LT(glm::length(pivot_point(p) - before), 1e-6);
  for (int d = 0; d < 6; ++d) EXPECT_EQ(frame[static_cast<std::size_t>(d)], frame0[static_cast<std::size_t>(d)]) << "joint_Root channel " << d;
}

// What read_bvh keeps is what the whole motion gives, so a command that holds one frame of the
// file (track --init-bvh) builds the same body as one that holds all of it.
TEST_P(Bandai, TheImportedMappingIsTheWholeMotions) {
  const BvhFile& b = bvh(path_);
  EXPECT_EQ(b.skeleton.auto_mapping, auto_body_mapping(b.skeleton, b.motion.values));
  EXPECT_EQ(body_mapping_text(b.skeleton), b.skeleton.auto_mapping);
  BvhFile one = select_frames(b, 1, 1, 1, path_);
  EXPECT_EQ(body_mapping_text(one.skeleton), b.skeleton.auto_mapping);
}

INSTANTIATE_TEST_SUITE_P(Motions, Bandai,
                         ::testing::Values("dataset-1_bye_normal_001.bvh", "dataset-1_dance-short_normal_001.bvh",
                                           "dataset-1_kick_normal_001.bvh", "dataset-1_punch_normal_001.bvh"));

// A skeleton built in code: joints named by `names`, each the child of `parents[i]`, OFFSETs `offsets`.
Skeleton chain_skeleton(const std::vector<std::string>& names, const std::vector<int>& parents,
                        const std::vector<glm::dvec3>& offsets) {
  Skeleton s;
  for (std::size_t i = 0; i < names.size(); ++i) {
    Joint j;
    j.name = names[i];
    j.parent = parents[i];
    j.offset = offsets[i];
    j.first_channel = s.channel_count;
    j.channels = {Channel::Zrotation, Channel::Xrotation, Channel::Yrotation};
    s.channel_count += 3;
    s.joints.push_back(j);
  }
  for (std::size_t i = 0; i < s.joints.size(); ++i)
    if (s.children(static_cast<int>(i)).empty()) s.joints[i].end_site = glm::dvec3(0.0, 0.1, 0.0);
  return s;
}

std::string refusal(const Skeleton& s) {
  try {
    build_body_model(s);
  } catch (const Error& e) {
    return e.what();
  }
  return "no error";
}

TEST(AutoMapping, RefusesASkeletonWithoutHumanoidStructureNamingWhatIsMissing) {
  const Skeleton chain = chain_skeleton({"a", "b", "c", "d"}, {-1, 0, 1, 2}, {{0, 0, 0}, {0, 0.3, 0}, {0, 0.3, 0}, {0, 0.3, 0}});
  EXPECT_EQ(detect_skeleton_family(chain), "auto");
  EXPECT_EQ(refusal(chain),
            "automatic body mapping: no two leg chains: no two joints named foot or ankle on separate branches, nor two "
            "leaf chains (give a mapping file, docs/body_model.md)");

  // Legs and a head, but no arms.
  const Skeleton armless = chain_skeleton(
      {"Hips", "LeftUpLeg", "LeftLeg", "LeftFoot", "RightUpLeg", "RightLeg", "RightFoot", "Spine", "Neck", "Head"},
      {-1, 0, 1, 2, 0, 4, 5, 0, 7, 8},
      {{0, 1, 0}, {0.1, 0, 0}, {0, -0.45, 0}, {0, -0.45, 0}, {-0.1, 0, 0}, {0, -0.45, 0}, {0, -0.45, 0}, {0, 0.3, 0}, {0, 0.25, 0}, {0, 0.1, 0}});
  EXPECT_EQ(refusal(armless),
            "automatic body mapping: no two arm chains branch from the spine between the hips joint 'Hips' and the head "
            "'Head' (give a mapping file, docs/body_model.md)");
  EXPECT_TRUE(imported_auto_mapping(armless, {}).empty());
}

// Without telling names, the legs are the two lowest chains, the head the highest, the arms the
// spine's longest side chains, each cut where its two longest bones meet; sides from geometry.
TEST(AutoMapping, FindsAnUnnamedFigureByGeometry) {
  // X left, Y up, the toes point +Z (forward); no position channels.
  std::vector<std::string> names;
  for (int i = 0; i < 22; ++i) names.push_back("j" + std::to_string(i));
  const Skeleton s = chain_skeleton(
      names, {-1, 0, 1, 2, 3, 0, 5, 6, 7, 0, 9, 10, 11, 12, 11, 14, 15, 16, 11, 18, 19, 20},
      {{0, 1, 0},                                                      // j0 pelvis
       {-0.1, 0, 0}, {0, -0.45, 0}, {0, -0.45, 0}, {0, -0.05, 0.15},   // j1..j4 right leg, toe
       {0.1, 0, 0}, {0, -0.45, 0}, {0, -0.45, 0}, {0, -0.05, 0.15},    // j5..j8 left leg, toe
       {0, 0.25, 0}, {0, 0.25, 0}, {0, 0.05, 0},                       // j9..j11 spine
       {0, 0.1, 0}, {0, 0.12, 0},                                      // j12 neck, j13 head
       {0.02, 0, 0}, {0.15, 0, 0}, {0.28, 0, 0}, {0.25, 0, 0},         // j14..j17 left clavicle, shoulder, elbow, wrist
       {-0.02, 0, 0}, {-0.15, 0, 0}, {-0.28, 0, 0}, {-0.25, 0, 0}});   // j18..j21 right
  const Humanoid h = find_humanoid(s, {});
  EXPECT_EQ(h.pelvis, 0);
  EXPECT_EQ(h.head, 13);
  EXPECT_EQ(h.neck, 12);
  EXPECT_EQ(h.torso, 9);
  EXPECT_EQ(h.legs[0].thigh, 5);   // left: +X, the left of the toes' forward
  EXPECT_EQ(h.legs[0].knee, 6);
  EXPECT_EQ(h.legs[0].ankle, 7);
  EXPECT_EQ(h.legs[0].toe, 8);
  EXPECT_EQ(h.legs[1].thigh, 1);
  EXPECT_EQ(h.arms[0].clavicle, 14);
  EXPECT_EQ(h.arms[0].upper, 15);
  EXPECT_EQ(h.arms[0].fore, 16);
  EXPECT_EQ(h.arms[0].hand, 17);
  EXPECT_EQ(h.arms[1].upper, 19);
  EXPECT_EQ(h.motion, -1);   // no position channels: a body without Roberts' DOFs
  const BodyModel body = parse_body_mapping(s, auto_body_mapping(s, {}), "auto");
  EXPECT_TRUE(body.roberts22.empty());
  EXPECT_EQ(body.parts.size(), 15u);
}

}  // namespace
}  // namespace hypotrack
