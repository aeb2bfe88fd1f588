// The committed Pose2Sim skeleton and first pose (data/pose2sim/) against the real clip: the model
// lies over the athlete in all four views of frame 0. Needs ../shared/data (skipped without it).
#include <gtest/gtest.h>

#include <fstream>

#include "hypotrack/eval/silhouette_iou.hpp"
#include "hypotrack/io/bvh.hpp"
#include "hypotrack/track/tracker.hpp"

namespace hypotrack {
namespace {

TEST(Pose2SimFirstPose, LiesOverTheAthleteInEveryView) {
  const std::filesystem::path clip = std::filesystem::path(HYPOTRACK_SHARED_DATA) / "video" / "pose2sim_single";
  if (std::string(HYPOTRACK_SHARED_DATA).empty() || !std::filesystem::exists(clip / "cam01.mp4"))
    GTEST_SKIP() << "no shared data at " << clip;
  const std::filesystem::path data(HYPOTRACK_DATA_DIR);
  const InitialPose init = initial_pose_from_json(data / "pose2sim" / "first_pose.json", data / "pose2sim" / "athlete.bvh");
  // A one-frame track folder holding the given pose, scored as any track is.
  const auto dir = std::filesystem::temp_directory_path() / ("hypotrack_pose2sim_first_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  write_bvh(dir / "motion.bvh", init.skeleton);
  std::ofstream(dir / "frames.jsonl") << "{\"frame\": 0}\n";
  std::vector<std::filesystem::path> videos;
  for (int k = 1; k <= 4; ++k) videos.push_back(clip / ("cam0" + std::to_string(k) + ".mp4"));
  SilhouetteIouOptions o;
  o.median_frames = 25;
  const SilhouetteIouReport r = evaluate_silhouette_iou(dir, videos, data / "calib" / "pose2sim.yaml", {}, o);
  std::filesystem::remove_all(dir);
  ASSERT_EQ(r.iou.size(), 4u);
  // Measured 0.28-0.47 (docs/pose2sim.md: the median reference is poor on this clip, so the floor is
  // low; it guards the committed files against edits that move the model off the athlete).
  for (std::size_t v = 0; v < 4; ++v) {
    std::cout << r.views[v] << " IoU " << r.iou[v][0] << "\n";
    EXPECT_GT(r.iou[v][0], 0.22) << r.views[v];
  }
  // The skeleton is the athlete's size: head top 1.73 m above the floor at the skeleton's frame.
  const auto markers = humaneva_markers(init.skeleton.skeleton, build_body_model(init.skeleton.skeleton),
                                        read_bvh(data / "pose2sim" / "athlete.bvh").motion.frame(0));
  EXPECT_NEAR(markers.back().y, 1.73, 0.01);
}

}  // namespace
}  // namespace hypotrack
