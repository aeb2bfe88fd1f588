// The body model's COCO keypoints on the real CMU motions of every built-in family: limb
// keypoints at their joints, the face in front of the head in the direction the person walks,
// left keypoints on the body's left, and every keypoint moving rigidly with its part.
#include "hypotrack/keypoints/model_keypoints.hpp"

#include <gtest/gtest.h>

#include "hypotrack/io/bvh.hpp"
#include "hypotrack/util/error.hpp"

namespace hypotrack {
namespace {

const std::filesystem::path k_data = HYPOTRACK_DATA_DIR;

glm::dvec3 joint_position(const Skeleton& s, std::span<const double> frame, std::string_view joint) {
  std::vector<glm::dmat4> world(s.joints.size());
  forward_kinematics_metric(s, frame, world);
  return glm::dvec3(world.at(static_cast<std::size_t>(s.find(joint)))[3]);
}

TEST(ModelKeypoints, LimbKeypointsAreTheirJoints) {
  const BvhFile bvh = read_bvh(k_data / "mocap" / "cmu_131_01_start_walk_stop.bvh");
  const BodyModel body = build_body_model(bvh.skeleton);
  const KeypointModel model = default_keypoint_model(bvh.skeleton, body, bvh.motion.frame(0));
  const auto frame = bvh.motion.frame(400);
  const auto k = model_keypoints(bvh.skeleton, body, model, frame);
  // 3dsMax naming: LeftShoulder is the clavicle, LeftArm... the mapping's parts start where
  // data/body/3dsmax.yaml puts them; the elbows and wrists are the forearm and hand joints.
  const int forearm = body.parts[static_cast<std::size_t>(body.find("left_lower_arm"))].bone;
  EXPECT_LT(glm::length(k[7] - joint_position(bvh.skeleton, frame, bvh.skeleton.joints[forearm].name)), 1e-9);
  const int shin = body.parts[static_cast<std::size_t>(body.find("right_lower_leg"))].bone;
  EXPECT_LT(glm::length(k[14] - joint_position(bvh.skeleton, frame, bvh.skeleton.joints[shin].name)), 1e-9);
}

TEST(ModelKeypoints, TheFaceLooksWhereThePersonWalksOnEveryFamily) {
  // Frames where each walks straight ahead (131_01 turns and side-steps before 500).
  for (const auto& [file, start] : {std::pair{"cmu_131_01_start_walk_stop.bvh", 540}, std::pair{"cmu_02_01_walk_iclone.bvh", 57}}) {
    const BvhFile bvh = read_bvh(k_data / "mocap" / file);
    const BodyModel body = build_body_model(bvh.skeleton);
    const int stop = start + static_cast<int>(0.5 / bvh.motion.frame_time);
    const KeypointModel model = default_keypoint_model(bvh.skeleton, body, bvh.motion.frame(start));
    const auto a = model_keypoints(bvh.skeleton, body, model, bvh.motion.frame(start));
    const auto b = model_keypoints(bvh.skeleton, body, model, bvh.motion.frame(stop));
    glm::dvec3 walk = 0.5 * (b[11] + b[12]) - 0.5 * (a[11] + a[12]);
    walk.y = 0;
    ASSERT_GT(glm::length(walk), 0.2) << file;   // half a second of walking
    walk = glm::normalize(walk);
    const glm::dvec3 ears = 0.5 * (a[3] + a[4]);
    EXPECT_GT(glm::dot(glm::normalize(a[0] - ears), walk), 0.7) << file;   // the nose ahead of the ears
    // Left is left: up × the direction of walking.
    const glm::dvec3 left = glm::cross(glm::dvec3(0, 1, 0), walk);
    for (int k : {1, 3, 5, 7, 11, 13, 15})
      EXPECT_GT(glm::dot(a[k] - a[k + 1], left), 0.0) << file << " keypoint " << coco_keypoint_names()[k];
    // Nose above the shoulders, shoulders above hips, hips above knees above ankles.
    EXPECT_GT(a[0].y, a[5].y);
    EXPECT_GT(a[5].y, a[11].y);
    EXPECT_GT(a[11].y, a[13].y);
    EXPECT_GT(a[13].y, a[15].y);
  }
}

TEST(ModelKeypoints, NeedTheStandardParts) {
  const BvhFile bvh = read_bvh(k_data / "mocap" / "cmu_01_01_forward_jumps.bvh");
  BodyModel body = build_body_model(bvh.skeleton);
  body.parts.erase(body.parts.begin() + body.find("head"));
  try {
    default_keypoint_model(bvh.skeleton, body, bvh.motion.frame(0));
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("no head part"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace hypotrack
