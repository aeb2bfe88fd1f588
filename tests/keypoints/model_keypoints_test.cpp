// The body model's COCO keypoints on the real CMU motions of every built-in family: limb
// keypoints at their joints, the face in front of the head in the direction the person walks,
// left keypoints on the body's left, and every keypoint moving rigidly with its part.
#include "hypotrack/keypoints/model_keypoints.hpp"

#include <gtest/gtest.h>

#include "hypotrack/io/bvh.hpp"
#include "hypotrack/model/camera.hpp"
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

// The refit recovers offsets that detections in two views show, keeps what one view cannot
// see (the depth along its ray), leaves out a detection past the gate, and moves no keypoint
// farther than max_shift.
TEST(ModelKeypoints, RefitRecoversTheOffsetsTheViewsShow) {
  const BvhFile bvh = read_bvh(k_data / "mocap" / "cmu_131_01_start_walk_stop.bvh");
  const BodyModel body = build_body_model(bvh.skeleton);
  const auto frame = bvh.motion.frame(600);
  const KeypointModel start = default_keypoint_model(bvh.skeleton, body, frame);
  std::vector<glm::dmat4> parts(body.parts.size());
  body.part_transforms(bvh.skeleton, frame, parts);
  // The person's keypoints 4 cm off the defaults (each along its part's x), seen by two cameras.
  KeypointModel truth = start;
  for (auto& p : truth.points) p.offset += glm::dvec3(0.04, 0.0, 0.0);
  std::array<glm::dvec3, kCocoKeypointCount> world;
  model_keypoints(truth, parts, world);
  const glm::dvec3 centre = 0.5 * (world[11] + world[12]);
  std::vector<Camera> cameras;
  for (const glm::dvec3 eye : {centre + glm::dvec3(0, 0.3, 4), centre + glm::dvec3(4, 0.3, 0)})
    cameras.push_back(look_at_camera(640, 480, eye, centre, 2.0, 0.8));
  std::vector<KeypointSet> seen(cameras.size());
  for (std::size_t v = 0; v < cameras.size(); ++v)
    for (int k = 0; k < kCocoKeypointCount; ++k) {
      const glm::dvec2 uv = cameras[v].project_distorted(world[static_cast<std::size_t>(k)]);
      seen[v][static_cast<std::size_t>(k)] = {static_cast<float>(uv.x - 0.5), static_cast<float>(uv.y - 0.5), 0.9f};
    }
  KeypointFitOptions options;
  options.prior = 1.0;
  const KeypointModel fitted = fit_keypoint_model(start, std::span(&parts, 1), cameras, std::span(&seen, 1), options);
  for (int k = 0; k < kCocoKeypointCount; ++k)
    EXPECT_LT(glm::length(fitted.points[static_cast<std::size_t>(k)].offset - truth.points[static_cast<std::size_t>(k)].offset),
              2e-3)
        << coco_keypoint_names()[k];

  // One view: the keypoints move across its rays, not along them.
  const std::vector<Camera> one = {cameras[0]};
  const std::vector<KeypointSet> one_seen = {seen[0]};
  options.prior = 2000.0;
  const KeypointModel single = fit_keypoint_model(start, std::span(&parts, 1), one, std::span(&one_seen, 1), options);
  std::array<glm::dvec3, kCocoKeypointCount> before, after;
  model_keypoints(start, parts, before);
  model_keypoints(single, parts, after);
  for (int k = 0; k < kCocoKeypointCount; ++k) {
    const glm::dvec2 reprojected = cameras[0].project_distorted(after[static_cast<std::size_t>(k)]) - glm::dvec2(0.5);
    const Keypoint2D& d = seen[0][static_cast<std::size_t>(k)];
    EXPECT_LT(glm::length(reprojected - glm::dvec2(d.x, d.y)), 0.5) << coco_keypoint_names()[k];
    const double depth_change = cameras[0].to_camera(after[static_cast<std::size_t>(k)]).z -
                                cameras[0].to_camera(before[static_cast<std::size_t>(k)]).z;
    EXPECT_LT(std::abs(depth_change), 0.01) << coco_keypoint_names()[k];
  }

  // A detection far off is left out by the gate; without the gate no keypoint moves past max_shift.
  std::vector<KeypointSet> far = seen;
  far[0][9].x += 200.0f;
  far[1][9].x += 200.0f;
  options.prior = 1.0;
  options.gate = 50.0;
  const KeypointModel gated = fit_keypoint_model(start, std::span(&parts, 1), cameras, std::span(&far, 1), options);
  EXPECT_EQ(gated.points[9].offset, start.points[9].offset);
  options.gate = 0.0;
  const KeypointModel shifted = fit_keypoint_model(start, std::span(&parts, 1), cameras, std::span(&far, 1), options);
  EXPECT_LE(glm::length(shifted.points[9].offset - start.points[9].offset), options.max_shift + 1e-9);
  EXPECT_GT(glm::length(shifted.points[9].offset - start.points[9].offset), 0.1);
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
