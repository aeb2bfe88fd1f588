#include "hypotrack/model/body_model.hpp"

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <unistd.h>

#include "hypotrack/io/bvh.hpp"
#include "hypotrack/util/error.hpp"

namespace hypotrack {
namespace {

namespace fs = std::filesystem;

struct Sample {
  const char* file;
  const char* family;
};
constexpr Sample kSamples[] = {
    {"cmu_01_01_forward_jumps.bvh", "cgspeed"},
    {"cmu_131_01_start_walk_stop.bvh", "3dsmax"},
    {"cmu_60_12_salsa_lead_scaled.bvh", "secondlife"},
    {"cmu_02_01_walk_iclone.bvh", "ccbase"},
};

const BvhFile& sample(const std::string& file) {
  static std::map<std::string, BvhFile> cache;
  auto it = cache.find(file);
  if (it == cache.end()) it = cache.emplace(file, read_bvh(fs::path(HYPOTRACK_DATA_DIR) / "mocap" / file)).first;
  return it->second;
}

std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Rotation part orthonormal with determinant +1, last row (0, 0, 0, 1).
void expect_rigid(const glm::dmat4& m, const std::string& what) {
  const glm::dmat3 r(m);
  const glm::dmat3 rtr = glm::transpose(r) * r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) EXPECT_NEAR(rtr[i][j], i == j ? 1.0 : 0.0, 1e-9) << what;
  EXPECT_NEAR(glm::determinant(r), 1.0, 1e-9) << what;
  EXPECT_EQ(m[0][3], 0.0);
  EXPECT_EQ(m[1][3], 0.0);
  EXPECT_EQ(m[2][3], 0.0);
  EXPECT_EQ(m[3][3], 1.0);
}

int marker(std::string_view name) {
  const auto names = humaneva_marker_names();
  return static_cast<int>(std::find(names.begin(), names.end(), name) - names.begin());
}

class RealFile : public ::testing::TestWithParam<Sample> {};

TEST_P(RealFile, FamilyDetectedAndBodyComplete) {
  const auto& bvh = sample(GetParam().file);
  EXPECT_EQ(detect_skeleton_family(bvh.skeleton), GetParam().family);
  const BodyModel body = build_body_model(bvh.skeleton);
  EXPECT_EQ(body.family, GetParam().family);
  ASSERT_EQ(body.parts.size(), 15u);
  for (std::size_t p = 0; p < 15; ++p) {
    EXPECT_EQ(body.parts[p].name, standard_part_names()[p]);
    EXPECT_EQ(body.find(body.parts[p].name), static_cast<int>(p));
    const Primitive& prim = body.parts[p].primitive;
    EXPECT_GT(prim.radius0.x, 0.01);
    EXPECT_LT(prim.radius0.x, 0.25);
    EXPECT_GT(prim.length, 0.05) << body.parts[p].name;
    EXPECT_LT(prim.length, 0.7) << body.parts[p].name;
    expect_rigid(body.parts[p].offset, body.parts[p].name);
  }
  EXPECT_EQ(body.find("tail"), -1);
  EXPECT_EQ(body.markers.size(), 15u);
  EXPECT_EQ(body.roberts22.size(), 22u);
}

TEST_P(RealFile, LimbAxesFollowTheBonesOverTheMotion) {
  const auto& bvh = sample(GetParam().file);
  const BodyModel body = build_body_model(bvh.skeleton);
  // Each limb part runs from one marker joint to the next.
  const std::vector<std::tuple<std::string, std::string, std::string>> limbs = {
      {"left_upper_arm", "left_shoulder", "left_elbow"},  {"right_upper_arm", "right_shoulder", "right_elbow"},
      {"left_lower_arm", "left_elbow", "left_wrist"},     {"right_lower_arm", "right_elbow", "right_wrist"},
      {"left_upper_leg", "left_hip", "left_knee"},        {"right_upper_leg", "right_hip", "right_knee"},
      {"left_lower_leg", "left_knee", "left_ankle"},      {"right_lower_leg", "right_knee", "right_ankle"}};
  std::vector<glm::dmat4> parts(body.parts.size());
  const int frames = bvh.motion.frame_count;
  for (int k = 0; k < frames; k += std::max(1, frames / 25)) {
    body.part_transforms(bvh.skeleton, bvh.motion.frame(k), parts);
    const auto m = humaneva_markers(bvh.skeleton, body, bvh.motion.frame(k));
    for (const auto& t : parts) expect_rigid(t, "part transform");
    for (const auto& [part, from, to] : limbs) {
      const glm::dmat4& t = parts[static_cast<std::size_t>(body.find(part))];
      const glm::dvec3 bone = m[static_cast<std::size_t>(marker(to))] - m[static_cast<std::size_t>(marker(from))];
      EXPECT_GT(glm::dot(glm::dvec3(t[2]), glm::normalize(bone)), 0.99) << part << " frame " << k;
      // The part starts at its joint and, with length auto, ends at the next one.
      EXPECT_LT(glm::length(glm::dvec3(t[3]) - m[static_cast<std::size_t>(marker(from))]), 1e-9) << part;
      const double len = body.parts[static_cast<std::size_t>(body.find(part))].primitive.length;
      EXPECT_NEAR(len, glm::length(bone), 1e-6) << part << " frame " << k;
    }
  }
}

TEST_P(RealFile, MarkersAreAnatomicallyPlausibleWhenStanding) {
  const auto& bvh = sample(GetParam().file);
  const BodyModel body = build_body_model(bvh.skeleton);
  const auto m = humaneva_markers(bvh.skeleton, body, bvh.motion.frame(0));  // frame 0 stands in all four
  ASSERT_EQ(m.size(), 15u);
  const auto at = [&m](std::string_view name) { return m[static_cast<std::size_t>(marker(name))]; };
  for (std::size_t i = 0; i < m.size(); ++i) {
    if (i != static_cast<std::size_t>(marker("head_top"))) {
      EXPECT_LT(m[i].y, at("head_top").y) << humaneva_marker_names()[i];
    }
    if (i != static_cast<std::size_t>(marker("left_ankle")) && i != static_cast<std::size_t>(marker("right_ankle"))) {
      EXPECT_GT(m[i].y, std::max(at("left_ankle").y, at("right_ankle").y)) << humaneva_marker_names()[i];
    }
  }
  const double stature = at("head_top").y - std::min(at("left_ankle").y, at("right_ankle").y);
  EXPECT_GT(stature, 1.15) << "head top to ankle";   // the Second Life sample is a 1.3 m figure
  EXPECT_LT(stature, 1.95) << "head top to ankle";
  const double hips = glm::length(at("left_hip") - at("right_hip"));
  EXPECT_GT(hips, 0.12);
  EXPECT_LT(hips, 0.4);
  EXPECT_LT(glm::length(at("pelvis") - 0.5 * (at("left_hip") + at("right_hip"))), 1e-12);
  // Shoulders above hips, knees between, neck between shoulders and head top.
  EXPECT_GT(at("left_shoulder").y, at("left_hip").y + 0.3);
  EXPECT_GT(at("left_hip").y, at("left_knee").y + 0.2);
  EXPECT_GT(at("neck").y, at("pelvis").y + 0.3);
  EXPECT_GT(at("head_top").y, at("neck").y + 0.15);
  EXPECT_LT(at("head_top").y, at("neck").y + 0.4);
  // Left is left: the left hip lies on the left of the facing direction (neck over pelvis, toes ahead).
  std::vector<glm::dmat4> parts(body.parts.size());
  body.part_transforms(bvh.skeleton, bvh.motion.frame(0), parts);
  const glm::dvec3 toes = glm::dvec3(parts[static_cast<std::size_t>(body.find("left_foot"))][2]);
  const glm::dvec3 up(0, 1, 0);
  const glm::dvec3 left_dir = at("left_hip") - at("right_hip");
  EXPECT_GT(glm::dot(glm::cross(up, glm::dvec3(toes.x, 0, toes.z)), left_dir), 0.0) << "facing +toes, left is up × forward";
}

TEST_P(RealFile, RegionNumberingRoundTrips) {
  const BodyModel body = build_body_model(sample(GetParam().file).skeleton);
  std::set<int> dense;
  int expected_base = 0;
  for (int p = 0; p < static_cast<int>(body.parts.size()); ++p) {
    const Part& part = body.parts[static_cast<std::size_t>(p)];
    const int side = part.grid.l_divisions * part.grid.theta_divisions;
    EXPECT_EQ(region_count(part), part.primitive.kind == PrimitiveKind::Ellipsoid ? side : side + 2);
    EXPECT_EQ(body.region_base(p), expected_base);
    for (int r = 0; r < region_count(part); ++r) {
      const std::uint32_t label = make_label(p, r);
      EXPECT_EQ(label_part(label), p);
      EXPECT_EQ(label_region(label), r);
      const int d = body.dense_region(label);
      EXPECT_EQ(d, body.region_base(p) + r);
      dense.insert(d);
    }
    EXPECT_THROW(body.dense_region(make_label(p, region_count(part))), std::out_of_range);
    expected_base += region_count(part);
  }
  EXPECT_EQ(body.atomic_region_count(), expected_base);
  EXPECT_EQ(static_cast<int>(dense.size()), expected_base);
  EXPECT_EQ(*dense.begin(), 0);
  EXPECT_EQ(*dense.rbegin(), expected_base - 1);
  EXPECT_EQ(body.dense_region(kBackgroundLabel), -1);
  EXPECT_THROW(body.dense_region(make_label(static_cast<int>(body.parts.size()), 0)), std::out_of_range);
}

INSTANTIATE_TEST_SUITE_P(Cmu, RealFile, ::testing::ValuesIn(kSamples),
                         [](const auto& p) { return std::string(p.param.family); });

TEST(BuiltinMappings, EmbeddedTextEqualsTheDataFiles) {
  ASSERT_EQ(builtin_mappings().size(), 4u);
  for (const auto& m : builtin_mappings()) {
    const fs::path file = fs::path(HYPOTRACK_DATA_DIR) / "body" / m.file_name;
    ASSERT_TRUE(fs::exists(file)) << file;
    EXPECT_EQ(read_text(file), m.text) << file << " differs from the embedded copy: re-run the CMake configure step";
    EXPECT_EQ(YAML::Load(std::string(m.text))["family"].Scalar(), m.family);
  }
}

// A mapping file given to build_body_model replaces the built-in one: a copy of the built-in
// text with the head lengthened builds a body whose head differs and nothing else.
TEST(BuiltinMappings, AGivenFileReplacesTheBuiltIn) {
  const auto& skel = sample("cmu_01_01_forward_jumps.bvh").skeleton;
  std::string text(builtin_mappings()[0].text);
  const std::string head = "kind: ellipsoid, radius0: [0.075, 0.095], length: 0.23,";
  const auto at = text.find(head);
  ASSERT_NE(at, std::string::npos);
  text.replace(at, head.size(), "kind: ellipsoid, radius0: [0.075, 0.095], length: 0.31,");
  const fs::path file = fs::temp_directory_path() / ("hypotrack_long_head_" + std::to_string(::getpid()) + ".yaml");
  std::ofstream(file) << text;
  const BodyModel a = build_body_model(skel);
  const BodyModel b = build_body_model(skel, file);
  fs::remove(file);
  ASSERT_EQ(a.parts.size(), b.parts.size());
  const std::size_t head_part = static_cast<std::size_t>(a.find("head"));
  for (std::size_t p = 0; p < a.parts.size(); ++p) {
    EXPECT_EQ(a.parts[p].bone, b.parts[p].bone);
    EXPECT_EQ(a.parts[p].offset, b.parts[p].offset);
    EXPECT_EQ(a.parts[p].primitive.length, p == head_part ? 0.23 : b.parts[p].primitive.length) << a.parts[p].name;
  }
  EXPECT_EQ(b.parts[head_part].primitive.length, 0.31);
  // No file (every --body option's default) is the built-in mapping.
  const BodyModel c = build_body_model(skel, fs::path());
  EXPECT_EQ(c.parts[head_part].primitive.length, 0.23);
  EXPECT_EQ(c.parts.size(), a.parts.size());
}

// YAML → JSON text, numbers as numbers, to check that JSON mappings read the same.
nlohmann::json to_json(const YAML::Node& n) {
  if (n.IsMap()) {
    nlohmann::json j = nlohmann::json::object();
    for (const auto& kv : n) j[kv.first.Scalar()] = to_json(kv.second);
    return j;
  }
  if (n.IsSequence()) {
    nlohmann::json j = nlohmann::json::array();
    for (const auto& c : n) j.push_back(to_json(c));
    return j;
  }
  long long i = 0;
  if (YAML::convert<long long>::decode(n, i)) return i;
  double v = 0.0;
  if (YAML::convert<double>::decode(n, v)) return v;
  return n.Scalar();
}

TEST(Mapping, JsonReadsLikeYaml) {
  const auto& skel = sample("cmu_131_01_start_walk_stop.bvh").skeleton;
  const auto& builtin = builtin_mappings()[1];
  ASSERT_EQ(builtin.family, "3dsmax");
  const std::string json = to_json(YAML::Load(std::string(builtin.text))).dump(2);
  const BodyModel a = parse_body_mapping(skel, builtin.text, "a.yaml");
  const BodyModel b = parse_body_mapping(skel, json, "b.json");
  ASSERT_EQ(a.parts.size(), b.parts.size());
  for (std::size_t p = 0; p < a.parts.size(); ++p) {
    EXPECT_EQ(a.parts[p].offset, b.parts[p].offset);
    EXPECT_EQ(a.parts[p].primitive.length, b.parts[p].primitive.length);
    EXPECT_EQ(a.parts[p].primitive.radius0, b.parts[p].primitive.radius0);
  }
  EXPECT_EQ(b.roberts22.size(), 22u);
}

TEST(Mapping, PartFrameXAxisRule) {
  // Bone along file +X (a T-pose arm): x is the joint's +Y; along -Y (a leg): x is the joint's +X.
  const auto& skel = sample("cmu_01_01_forward_jumps.bvh").skeleton;
  const BodyModel body = build_body_model(skel);
  const glm::dmat4& arm = body.parts[static_cast<std::size_t>(body.find("left_upper_arm"))].offset;
  EXPECT_NEAR(glm::dvec3(arm[0]).y, 1.0, 1e-9);
  EXPECT_NEAR(glm::dvec3(arm[2]).x, 1.0, 1e-9);
  const glm::dmat4& thigh = body.parts[static_cast<std::size_t>(body.find("left_upper_leg"))].offset;
  EXPECT_GT(glm::dvec3(thigh[0]).x, 0.9);
  EXPECT_NEAR(glm::dot(glm::dvec3(thigh[0]), glm::dvec3(thigh[2])), 0.0, 1e-12);
  // The pelvis origin sits 0.16 m down its own axis from the Hips joint.
  const glm::dmat4& pelvis = body.parts[0].offset;
  EXPECT_NEAR(glm::length(glm::dvec3(pelvis[3])), 0.16, 1e-12);
  EXPECT_LT(glm::dvec3(pelvis[3]).y, 0.0);
}

TEST(Markers, DefaultsAndOverrides) {
  const auto& bvh = sample("cmu_01_01_forward_jumps.bvh");
  const auto& skel = bvh.skeleton;
  const auto f = bvh.motion.frame(1000);   // mid-jump: the spine bends, so the torso end leaves the neck
  std::string text(builtin_mappings()[0].text);
  const std::string neck = "markers:\n  neck: {joint: Neck1}\n";
  ASSERT_NE(text.find(neck), std::string::npos);
  std::vector<glm::dmat4> world(skel.joints.size());
  forward_kinematics_metric(skel, f, world);
  const glm::dvec3 neck1(world[static_cast<std::size_t>(skel.find("Neck1"))][3]);
  const glm::dvec3 head(world[static_cast<std::size_t>(skel.find("Head"))][3]);

  const BodyModel builtin = build_body_model(skel);
  EXPECT_LT(glm::length(humaneva_markers(skel, builtin, f)[13] - neck1), 1e-12);

  // Without the override the neck is the end of the torso axis, near (not at) the neck joint.
  std::string plain = text;
  plain.replace(plain.find(neck), neck.size(), "");
  const BodyModel body = parse_body_mapping(skel, plain, "plain.yaml");
  const auto m = humaneva_markers(skel, body, f);
  std::vector<glm::dmat4> parts(body.parts.size());
  body.part_transforms(skel, f, parts);
  const Part& torso = body.parts[1];
  EXPECT_LT(glm::length(m[13] - glm::dvec3(parts[1] * glm::dvec4(0, 0, torso.primitive.length, 1))), 1e-12);
  EXPECT_GT(glm::length(m[13] - neck1), 1e-6);
  EXPECT_LT(glm::length(m[13] - neck1), 0.05);

  // Other forms: a mean of joints, a fraction along a part.
  std::string custom = text;
  custom.replace(custom.find(neck), neck.size(),
                 "markers:\n  neck: {joints: [Neck1, Head]}\n  head_top: {part: head, l: 0.5}\n");
  const BodyModel c = parse_body_mapping(skel, custom, "custom.yaml");
  const auto mc = humaneva_markers(skel, c, f);
  EXPECT_LT(glm::length(mc[13] - 0.5 * (neck1 + head)), 1e-12);
  const Part& h = c.parts[2];
  const glm::dmat4 head_frame = world[static_cast<std::size_t>(h.bone)] * h.offset;
  EXPECT_LT(glm::length(mc[14] - glm::dvec3(head_frame * glm::dvec4(0, 0, 0.5 * h.primitive.length, 1))), 1e-12);

  std::string bad = text;
  bad.replace(bad.find(neck), neck.size(), "markers:\n  nose: {joint: Head}\n");
  EXPECT_THROW(parse_body_mapping(skel, bad, "bad.yaml"), Error);
}

// ---- errors name the file and the key ---------------------------------------------------------

class MappingErrors : public ::testing::Test {
protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("hypotrack_body_test_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  // The cgspeed mapping with one line replaced; returns the Error message from building it.
  std::string error_for(const std::string& from, const std::string& to) {
    std::string text(builtin_mappings()[0].text);
    const auto at = text.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    if (at != std::string::npos) text.replace(at, from.size(), to);
    const fs::path file = dir_ / "broken.yaml";
    std::ofstream(file) << text;
    try {
      build_body_model(sample("cmu_01_01_forward_jumps.bvh").skeleton, file);
    } catch (const Error& e) {
      return e.what();
    }
    return "no error";
  }

  fs::path dir_;
};

TEST_F(MappingErrors, UnknownPartName) {
  const std::string msg = error_for("{name: left_hand,", "{name: left_paw,");
  EXPECT_NE(msg.find("broken.yaml:"), std::string::npos) << msg;
  EXPECT_NE(msg.find("parts[7].name"), std::string::npos) << msg;
  EXPECT_NE(msg.find("left_paw"), std::string::npos) << msg;
}

TEST_F(MappingErrors, MissingBone) {
  const std::string msg = error_for("bone: LeftHand, ", "");
  EXPECT_NE(msg.find("broken.yaml:"), std::string::npos) << msg;
  EXPECT_NE(msg.find("parts[7]"), std::string::npos) << msg;
  EXPECT_NE(msg.find("missing key 'bone'"), std::string::npos) << msg;
}

TEST_F(MappingErrors, EveryKindOfMistakeIsNamed) {
  const std::vector<std::tuple<std::string, std::string, std::string>> cases = {
      {"bone: LeftHand,", "bone: LeftPaw,", "parts[7].bone: no joint 'LeftPaw'"},
      {"to: LFingers,", "to: LeftFoot,", "parts[7].to: joint 'LeftFoot' is not below bone 'LeftHand'"},
      {"kind: ellipsoid, radius0: [0.025", "kind: blob, radius0: [0.025", "parts[7].kind: unknown primitive kind"},
      {"radius0: [0.025, 0.045]", "radius0: [0.025, -1]", "parts[7].radius0"},
      {"length: 0.18", "length: long", "parts[7].length: must be a finite number"},
      {"length: 0.18", "lenght: 0.18", "parts[7].lenght: unknown key"},
      {"radius0: [0.025, 0.045], length: 0.18", "radius0: [0.025, 0.045], taper: 2, length: 0.18",
       "parts[7].taper: only cones have a taper"},
      {"  - {name: right_foot", "  - {name: left_foot", "parts[14].name: part 'left_foot' given twice"},
      {"{l_divisions: 4, theta_divisions: 8}", "{l_divisions: 0, theta_divisions: 8}", "grid.l_divisions"},
      {"{joint: LeftLeg, hinge: [0.939693, 0.342020, 0]", "{joint: LeftLeg, channel: Wrotation",
       "roberts22[17].channel: joint 'LeftLeg' has no channel 'Wrotation'"},
      {"{joint: Hips, channel: Yposition}", "{joint: Hips, channel: Xposition}", "roberts22[1]: drives a channel"},
      {"limits: [-10, 160]}", "limits: [160, -10]}", "limits: lower limit above upper"},
      {"family: cgspeed", "family: [cgspeed", "not valid YAML"},
  };
  for (const auto& [from, to, expected] : cases) {
    const std::string msg = error_for(from, to);
    EXPECT_NE(msg.find("broken.yaml:"), std::string::npos) << msg;
    EXPECT_NE(msg.find(expected), std::string::npos) << "expected '" << expected << "' in: " << msg;
  }
}

TEST_F(MappingErrors, MissingFileAndMissingParts) {
  const auto& skel = sample("cmu_01_01_forward_jumps.bvh").skeleton;
  try {
    build_body_model(skel, dir_ / "absent.yaml");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("absent.yaml"), std::string::npos) << e.what();
  }
  try {
    parse_body_mapping(skel, "family: x\nparts:\n  - {name: head, bone: Head, to: end_site, kind: ellipsoid, radius0: 0.1}\n",
                       "small.yaml");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("small.yaml:3: parts: missing part(s): pelvis, torso"), std::string::npos)
        << e.what();
  }
}

TEST(Family, UnknownSkeletonHasNoBuiltIn) {
  Skeleton s;
  s.joints.resize(2);
  s.joints[0].name = "root";
  s.joints[1].name = "tip";
  s.joints[1].parent = 0;
  EXPECT_EQ(detect_skeleton_family(s), "auto");
  EXPECT_THROW(build_body_model(s), Error);   // the automatic mapping finds no humanoid (auto_mapping_test)
  EXPECT_THROW(humaneva_markers(s, BodyModel{}, std::vector<double>{}), Error);
}

TEST(Names, FifteenPartsAndMarkers) {
  EXPECT_EQ(standard_part_names().size(), 15u);
  EXPECT_EQ(humaneva_marker_names().size(), 15u);
  EXPECT_EQ(standard_part_names()[0], "pelvis");
  EXPECT_EQ(humaneva_marker_names()[14], "head_top");
}

}  // namespace
}  // namespace hypotrack
