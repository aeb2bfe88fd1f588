// The MakeHuman mesh retargeted onto each skeleton family: skinned joints against the BVH's
// forward kinematics, and its silhouette against the tracker's primitive body.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>

#include "hypotrack/io/bvh.hpp"
#include "hypotrack/model/body_model.hpp"
#include "hypotrack/render/renderer.hpp"
#include "hypotrack/synth/human_mesh.hpp"
#include "hypotrack/synth/mesh_renderer.hpp"
#include "hypotrack/synth/retarget.hpp"
#include "hypotrack/synth/synth.hpp"
#include "hypotrack/util/error.hpp"

namespace hypotrack {
namespace {

const std::filesystem::path kData = HYPOTRACK_DATA_DIR;

const HumanMesh& mesh() {
  static const HumanMesh m = load_human_mesh(kData / "mesh" / "makehuman");
  return m;
}

TEST(HumanMesh, LoadsTheBaseMeshRigAndWeights) {
  const HumanMesh& m = mesh();
  EXPECT_EQ(m.rest.size(), 19158u);
  EXPECT_GT(m.triangles.size(), 20000u);
  EXPECT_EQ(m.bones.size(), 163u);
  EXPECT_EQ(m.bones.front().parent, -1);
  for (std::size_t b = 0; b < m.bones.size(); ++b) EXPECT_LT(m.bones[b].parent, static_cast<int>(b));
  for (const auto& w : m.weights) {
    double sum = 0;
    for (const auto& [bone, weight] : w) sum += weight;
    ASSERT_NEAR(sum, 1.0, 1e-9);
  }
  // About 1.69 m tall, Y up.
  double lo = 1e9, hi = -1e9;
  for (const auto& t : m.triangles)
    for (int k = 0; k < 3; ++k) lo = std::min(lo, m.rest[t[k]].y), hi = std::max(hi, m.rest[t[k]].y);
  EXPECT_NEAR(hi - lo, 1.69, 0.05);
}

TEST(HumanMesh, MorphTargetsMoveVertices) {
  HumanMesh m = mesh();
  const auto names = morph_target_names(kData / "mesh" / "makehuman");
  ASSERT_FALSE(names.empty());
  apply_morph_target(m, kData / "mesh" / "makehuman", names.front(), 1.0);
  double moved = 0;
  for (std::size_t v = 0; v < m.rest.size(); ++v) moved = std::max(moved, glm::length(m.rest[v] - mesh().rest[v]));
  EXPECT_GT(moved, 0.005);
  EXPECT_THROW(apply_morph_target(m, kData / "mesh" / "makehuman", "no-such-shape", 1.0), Error);
}

struct Fitted {
  BvhFile bvh;
  std::unique_ptr<SkinnedBody> body;
};

Fitted fit(const std::string& file) {
  Fitted f{read_bvh(kData / "mocap" / file), nullptr};
  const RetargetMapping mapping = read_retarget_mapping(kData / "synth" / "retarget.yaml", detect_skeleton_family(f.bvh.skeleton));
  f.body = std::make_unique<SkinnedBody>(mesh(), f.bvh.skeleton, mapping, f.bvh.motion.frame(0));
  return f;
}

// The skinned centre of a rig joint's cube (its vertices skinned, then averaged).
glm::dvec3 skinned_joint(const SkinnedBody& body, const std::string& rig_joint, std::span<const glm::dmat4> transforms) {
  const auto& verts = mesh().joint_vertices.at(static_cast<std::size_t>(mesh().find_joint(rig_joint)));
  glm::dvec3 sum(0.0);
  for (int v : verts)
    sum += body.skin_point(body.fitted_rest()[static_cast<std::size_t>(v)], body.vertex_weights()[static_cast<std::size_t>(v)], transforms);
  return sum / static_cast<double>(verts.size());
}

// Every family retargets, and at frames away from the alignment pose the skinned knees, ankles,
// shoulders, elbows and wrists sit on the BVH joints (where the parent bone ends) within 5 mm.
class RetargetFamily : public ::testing::TestWithParam<std::pair<std::string, std::map<std::string, std::string>>> {};

TEST_P(RetargetFamily, SkinnedJointsFollowForwardKinematics) {
  const auto& [file, joints] = GetParam();
  const Fitted f = fit(file);
  std::vector<glm::dmat4> transforms, world(f.bvh.skeleton.joints.size());
  double worst = 0;
  for (int k : {f.bvh.motion.frame_count / 3, f.bvh.motion.frame_count - 1}) {
    f.body->driver_transforms(f.bvh.motion.frame(k), transforms);
    forward_kinematics_metric(f.bvh.skeleton, f.bvh.motion.frame(k), world);
    for (const auto& [bvh_joint, rig_bone] : joints) {
      const glm::dvec3 fk(world[static_cast<std::size_t>(f.bvh.skeleton.find(bvh_joint))][3]);
      const glm::dvec3 skinned = skinned_joint(*f.body, mesh().bones[static_cast<std::size_t>(mesh().find_bone(rig_bone))].head, transforms);
      EXPECT_LT(glm::length(skinned - fk), 0.005) << file << " frame " << k << " " << bvh_joint;
      worst = std::max(worst, glm::length(skinned - fk));
    }
  }
  std::cout << file << ": largest skinned joint error " << 1000.0 * worst << " mm\n";
  // The posed mesh is a person-sized thing around the skeleton.
  std::vector<glm::vec3> posed;
  f.body->pose(f.bvh.motion.frame(f.bvh.motion.frame_count / 3), posed);
  glm::vec3 lo(1e9f), hi(-1e9f);
  for (const auto& t : mesh().triangles)
    for (int c = 0; c < 3; ++c) lo = glm::min(lo, posed[t[c]]), hi = glm::max(hi, posed[t[c]]);
  EXPECT_GT(hi.y - lo.y, 1.0f) << file;   // mid-stride, bent knees
  EXPECT_LT(glm::length(hi - lo), 3.0f) << file;
}

INSTANTIATE_TEST_SUITE_P(
    Families, RetargetFamily,
    ::testing::Values(
        std::pair<std::string, std::map<std::string, std::string>>{
            "cmu_01_01_forward_jumps.bvh",
            {{"LeftLeg", "lowerleg01.L"}, {"RightFoot", "foot.R"}, {"LeftForeArm", "lowerarm01.L"}, {"RightHand", "wrist.R"}, {"LeftArm", "upperarm01.L"}}},
        std::pair<std::string, std::map<std::string, std::string>>{
            "cmu_131_01_start_walk_stop.bvh",
            {{"LeftKnee", "lowerleg01.L"}, {"RightAnkle", "foot.R"}, {"LeftElbow", "lowerarm01.L"}, {"RightWrist", "wrist.R"}, {"LeftShoulder", "upperarm01.L"}}},
        std::pair<std::string, std::map<std::string, std::string>>{
            "cmu_60_12_salsa_lead_scaled.bvh",
            {{"lShin", "lowerleg01.L"}, {"rFoot", "foot.R"}, {"lForeArm", "lowerarm01.L"}, {"rHand", "wrist.R"}, {"lShldr", "upperarm01.L"}}},
        std::pair<std::string, std::map<std::string, std::string>>{
            "cmu_02_01_walk_iclone.bvh",
            {{"CC_Base_L_Calf", "lowerleg01.L"}, {"CC_Base_R_Foot", "foot.R"}, {"CC_Base_L_Forearm", "lowerarm01.L"}, {"CC_Base_R_Hand", "wrist.R"}, {"CC_Base_L_Upperarm", "upperarm01.L"}}}));

TEST(Retarget, UnknownNamesAreErrors) {
  const BvhFile bvh = read_bvh(kData / "mocap" / "cmu_01_01_forward_jumps.bvh");
  RetargetMapping m = read_retarget_mapping(kData / "synth" / "retarget.yaml", "cgspeed");
  m.joints.front().rig.push_back("no_such_bone");
  EXPECT_THROW(SkinnedBody body(mesh(), bvh.skeleton, m, bvh.motion.frame(0)), Error);
  EXPECT_THROW(read_retarget_mapping(kData / "synth" / "retarget.yaml", "no_such_family"), Error);
}

// yaml-cpp's own exceptions (a bad conversion, operator[] on a scalar) become one-line Errors.
TEST(Retarget, MalformedMappingFilesAreErrors) {
  const auto file = std::filesystem::path(testing::TempDir()) / "hypotrack_bad_retarget.yaml";
  const auto error_of = [&](const std::string& text) {
    { std::ofstream(file) << text; }
    try {
      read_retarget_mapping(file, "cgspeed");
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(error_of("cgspeed:\n  up: [a, b]\n  lateral: [c, d]\n  joints:\n    ? [x]\n    : {rig: [r]}\n"),
            file.string() + ":5: a key must be a plain name, not a map or a list");
  EXPECT_EQ(error_of("5\n"), file.string() + ": expected a map from skeleton families to mappings");
  std::filesystem::remove(file);
}

// The mesh's silhouette is not the tracker's primitive body's: same pose, same camera.
TEST(Retarget, SilhouetteDiffersFromThePrimitiveBody) {
  const Fitted f = fit("cmu_01_01_forward_jumps.bvh");
  const BodyModel body = build_body_model(f.bvh.skeleton);
  const auto frame = f.bvh.motion.frame(200);
  const glm::dvec3 pelvis = humaneva_markers(f.bvh.skeleton, body, frame)[0];
  const Camera camera = place_cameras(1, 160, 120, pelvis, 0.3)[0];

  std::vector<glm::vec3> posed;
  f.body->pose(frame, posed);
  const std::vector<glm::vec3> rest(f.body->fitted_rest().begin(), f.body->fitted_rest().end());
  MeshRenderer renderer(mesh().triangles, rest, garments(mesh(), false), Clothing{});
  renderer.update(posed);
  cv::Mat image(camera.height, camera.width, CV_8UC3, cv::Scalar(0, 0, 0)), mask;
  renderer.render(camera, image, mask);

  RendererOptions options;
  options.backend = "embree";
  const auto primitive = make_renderer(options);
  BatchRequest request;
  request.skeleton = &f.bvh.skeleton;
  request.body = &body;
  request.hypotheses = 1;
  request.poses = frame;
  request.views = std::span<const Camera>(&camera, 1);
  request.outputs.labels = true;
  BatchResult result;
  primitive->render(request, result);

  int both = 0, either = 0, mesh_pixels = 0;
  for (int v = 0; v < camera.height; ++v)
    for (int u = 0; u < camera.width; ++u) {
      const bool a = mask.at<std::uint8_t>(v, u) != 0;
      const bool b = result.labels[result.image_offsets[0] + static_cast<std::size_t>(v * camera.width + u)] != kBackgroundLabel;
      both += a && b;
      either += a || b;
      mesh_pixels += a;
    }
  ASSERT_GT(mesh_pixels, 300);
  const double iou = static_cast<double>(both) / either;
  EXPECT_GT(iou, 0.4);    // the same person in the same pose...
  EXPECT_LT(iou, 0.9);    // ...with another body
  RecordProperty("iou", std::to_string(iou));
  std::cout << "silhouette IoU mesh vs primitives: " << iou << "\n";
}

}  // namespace
}  // namespace hypotrack
