// reproject against keypoints made by projecting a known motion's model keypoints through a
// calibration: the same motion gives 0 %, the motion shifted 5 cm across a camera's view gives
// 5 cm over the person's height, and a bystander among the detections is not the person.
#include "hypotrack/eval/reproject.hpp"

#include <gtest/gtest.h>

#include "error_of.hpp"
#include <unistd.h>

#include <algorithm>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>

#include "hypotrack/io/bvh.hpp"
#include "hypotrack/io/calibration.hpp"
#include "hypotrack/keypoints/model_keypoints.hpp"
#include "hypotrack/model/body_model.hpp"
#include "hypotrack/model/camera.hpp"
#include "hypotrack/util/error.hpp"

namespace hypotrack {
namespace {

namespace fs = std::filesystem;

struct Scene {
  fs::path dir, calib, keypoints;
  BvhFile motion;
  std::vector<Camera> cameras;
};

// Two cameras 8 m from the walker, one looking along -Z, one along -X; keypoints of every frame
// of the true motion (confidence 0.9, the ears 0.2) with a bystander 300 pixels to the left.
Scene make_scene(const std::string& name) {
  Scene s;
  s.dir = fs::temp_directory_path() / ("hypotrack_reproject_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(s.dir);
  fs::create_directories(s.dir);
  s.motion = select_frames(read_bvh(fs::path(HYPOTRACK_DATA_DIR) / "mocap" / "cmu_131_01_start_walk_stop.bvh"), 300, 330, 3, "walk");
  const BodyModel body = build_body_model(s.motion.skeleton);
  const KeypointModel model = default_keypoint_model(s.motion.skeleton, body, s.motion.motion.frame(0));
  const glm::dvec3 centre = humaneva_markers(s.motion.skeleton, body, s.motion.motion.frame(5))[0];
  s.cameras = {look_at_camera(800, 1000, centre + glm::dvec3(0, 0, 8), centre, 2.2, 0.8),
               look_at_camera(800, 1000, centre + glm::dvec3(8, 0, 0), centre, 2.2, 0.8)};
  s.cameras[0].name = "front";
  s.cameras[1].name = "side";
  s.calib = s.dir / "calib.yaml";
  write_calibration(s.calib, s.cameras);
  s.keypoints = s.dir / "keypoints";
  for (int f = 0; f < s.motion.motion.frame_count; ++f) {
    const auto world = model_keypoints(s.motion.skeleton, body, model, s.motion.motion.frame(f));
    for (std::size_t v = 0; v < s.cameras.size(); ++v) {
      KeypointSet person{}, bystander{};
      for (std::size_t k = 0; k < world.size(); ++k) {
        const glm::dvec2 p = s.cameras[v].project_distorted(world[k]) - glm::dvec2(0.5);
        const float c = k == 3 || k == 4 ? 0.2f : 0.9f;
        person[k] = {static_cast<float>(p.x), static_cast<float>(p.y), c};
        bystander[k] = {static_cast<float>(p.x - 300), static_cast<float>(p.y), c};
      }
      const std::vector<KeypointSet> people{bystander, person};
      fs::create_directories(openpose_json_path(s.keypoints, static_cast<int>(v) + 1, f).parent_path());
      write_openpose_json(openpose_json_path(s.keypoints, static_cast<int>(v) + 1, f), people);
    }
  }
  return s;
}

// A track folder of the motion moved `shift` metres along world X.
fs::path write_track(const Scene& s, const std::string& name, double shift) {
  const fs::path out = s.dir / name;
  fs::create_directories(out);
  BvhFile motion = s.motion;
  std::ofstream jsonl(out / "frames.jsonl");
  for (int k = 0; k < motion.motion.frame_count; ++k) {
    motion.motion.values[static_cast<std::size_t>(k * motion.skeleton.channel_count)] += shift / motion.skeleton.units.scale;
    jsonl << nlohmann::json{{"frame", k}}.dump() << "\n";
  }
  write_bvh(out / "motion.bvh", motion);
  return out;
}

TEST(Reproject, TheTrueMotionIsZeroAndAShiftIsItsShareOfTheHeight) {
  const Scene s = make_scene("known");
  const ReprojectReport same = reproject_keypoints(write_track(s, "same", 0.0), s.keypoints, s.calib, {});
  ASSERT_EQ(same.cameras.size(), 2u);
  EXPECT_EQ(same.cameras[1].name, "side");
  EXPECT_EQ(same.cameras[1].view, 2);
  for (const CameraReprojection& c : same.cameras) {
    EXPECT_EQ(c.frames, s.motion.motion.frame_count);
    EXPECT_LT(c.all.p90_pct, 1e-3) << c.name;
    // The ears (confidence 0.2) are below the 0.3 threshold: not compared.
    EXPECT_EQ(c.keypoints[3].count, 0);
    EXPECT_EQ(c.keypoints[0].count, s.motion.motion.frame_count);
    EXPECT_EQ(c.all.count, 15 * s.motion.motion.frame_count);
  }
  EXPECT_LT(same.all.median_pct, 1e-3);
  EXPECT_EQ(reproject_keypoints(write_track(s, "same", 0.0), s.keypoints, s.calib, {}, 0.1).all.count,
            17 * 2 * s.motion.motion.frame_count);

  // 5 cm across the front camera's view: 5 cm over the person's height (head top to the lower
  // ankle, as the front camera sees it nearly square on) at every keypoint.
  const BodyModel body = build_body_model(s.motion.skeleton);
  const KeypointModel model = default_keypoint_model(s.motion.skeleton, body, s.motion.motion.frame(0));
  std::vector<double> expected;
  for (int f = 0; f < s.motion.motion.frame_count; ++f) {
    const auto frame = s.motion.motion.frame(f);
    const auto world = model_keypoints(s.motion.skeleton, body, model, frame);
    const double height = humaneva_markers(s.motion.skeleton, body, frame)[14].y - std::min(world[15].y, world[16].y);
    expected.push_back(100.0 * 0.05 / height);
  }
  std::sort(expected.begin(), expected.end());
  const ReprojectReport shifted = reproject_keypoints(write_track(s, "shifted", 0.05), s.keypoints, s.calib, {"front"});
  ASSERT_EQ(shifted.cameras.size(), 1u);
  EXPECT_NEAR(shifted.cameras[0].all.median_pct, expected[expected.size() / 2], 0.05 * expected[expected.size() / 2]);
  // Along the side camera's line of sight the same shift is mostly depth: far less.
  const ReprojectReport side = reproject_keypoints(s.dir / "shifted", s.keypoints, s.calib, {"2"});
  EXPECT_LT(side.cameras[0].all.median_pct, 0.25 * shifted.cameras[0].all.median_pct);
}

TEST(Reproject, BadInputsAreOneLineErrors) {
  const Scene s = make_scene("bad");
  const fs::path track = write_track(s, "t", 0.0);
  EXPECT_EQ(error_of([&] { reproject_keypoints(track, s.keypoints, s.calib, {"3"}); }),
            s.calib.string() + ": no camera '3' (its cameras: front, side; or a number 1 to 2)");
  {
    std::ofstream jsonl(track / "frames.jsonl");
    for (int k = 0; k < s.motion.motion.frame_count; ++k) jsonl << nlohmann::json{{"frame", 100 + k}}.dump() << "\n";
  }
  EXPECT_EQ(error_of([&] { reproject_keypoints(track, s.keypoints, s.calib, {}); }),
            s.keypoints.string() + ": holds frames 0 to 10, the track 100 to 110: none in common");
  EXPECT_EQ(error_of([&] { reproject_keypoints(write_track(s, "t2", 0.0), s.keypoints, s.calib, {}, 0.95); }),
            s.keypoints.string() + ": no keypoint of confidence 0.95 or more in a tracked frame where the model is in view");
}

}  // namespace
}  // namespace hypotrack
