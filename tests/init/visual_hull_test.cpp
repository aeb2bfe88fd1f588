// The visual hull and the one-view blob on foregrounds of known poses: the primitive body rendered
// by the project's renderer in a ring of views and observed through the real pipeline
// (likelihood/synthetic: painted, noisy, against a learned background).
#include "hypotrack/init/visual_hull.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "hypotrack/util/error.hpp"
#include "init/init_scene.hpp"

namespace hypotrack {
namespace {

// Motion `file` at `frame`, `views` cameras, 320×240.
init_test::RenderedScene scene(const std::string& file, int frame, int views) {
  return init_test::rendered_scene(file, frame, views, 320, 240);
}

// The model's lowest point: its ankles, less the foot's depth below them, is not known exactly;
// the soles of these captures lie within a few centimetres of the floor.
TEST(VisualHull, FindsWhereAKnownPoseStandsAndHowTallItIs) {
  for (const auto& [file, frame] : {std::pair{"cmu_01_01_forward_jumps.bvh", 300}, std::pair{"cmu_60_12_salsa_lead_scaled.bvh", 800},
                                    std::pair{"cmu_02_01_walk_iclone.bvh", 70}}) {
    const init_test::RenderedScene s = scene(file, frame, 4);
    const VisualHull hull = carve_visual_hull(s.cameras, s.frames.observations);
    ASSERT_GT(hull.voxels, 0) << file;
    const glm::dvec3 pelvis = s.markers[0], head_top = s.markers[14];
    std::cout << file << ": " << hull.voxels << " voxels, location (" << hull.location.x << ", " << hull.location.z << ") against the pelvis ("
              << pelvis.x << ", " << pelvis.z << "), top " << hull.top_m << " against the head top " << head_top.y << ", bottom "
              << hull.bottom_m << ", axis (" << hull.axis.x << ", " << hull.axis.y << ")\n";
    EXPECT_EQ(hull.location.y, 0.0);
    EXPECT_LT(glm::length(glm::dvec2(hull.location.x - pelvis.x, hull.location.z - pelvis.z)), 0.05) << file;
    EXPECT_NEAR(hull.top_m, head_top.y, 0.05) << file;
    EXPECT_NEAR(hull.bottom_m, 0.0, 0.05) << file;
    // The hips' line runs near the major axis (either way along it).
    const glm::dvec3 hips = s.markers[1] - s.markers[2];
    const double across = std::abs(glm::dot(glm::normalize(glm::dvec2(hips.x, hips.z)), hull.axis));
    EXPECT_GT(hull.major_m, hull.minor_m);
    std::cout << "  |cos| between the hips' line and the axis " << across << "\n";
  }
}

// One view's foreground with the person's right arm missing, as a background that matches the
// sleeve would leave it: three views still carve the arm.
TEST(VisualHull, KeepsWhatOneViewMisses) {
  init_test::RenderedScene s = scene("cmu_01_01_forward_jumps.bvh", 300, 4);
  const VisualHull whole = carve_visual_hull(s.cameras, s.frames.observations);
  cv::Mat& fg = s.frames.foreground[1];
  const cv::Mat labels = s.frames.labels[1];
  for (int y = 0; y < fg.rows; ++y)
    for (int x = 0; x < fg.cols; ++x) {
      const int part = label_part(static_cast<std::uint32_t>(labels.at<int>(y, x)));
      if (part >= 0 && s.body.parts[static_cast<std::size_t>(part)].name.rfind("right_", 0) == 0 &&
          s.body.parts[static_cast<std::size_t>(part)].name.find("arm") != std::string::npos)
        fg.at<std::uint8_t>(y, x) = 0;
    }
  const VisualHull missing = carve_visual_hull(s.cameras, s.frames.observations);
  EXPECT_NEAR(missing.voxels, whole.voxels, 0.05 * whole.voxels);
  EXPECT_NEAR(missing.top_m, whole.top_m, 0.021);
  // A wholly empty view is the one that disagrees everywhere: the other three carve the hull alone.
  fg.setTo(0);
  const VisualHull blank = carve_visual_hull(s.cameras, s.frames.observations);
  EXPECT_GT(blank.voxels, 0.8 * whole.voxels);
  EXPECT_LE(blank.voxels, whole.voxels);
  EXPECT_NEAR(blank.top_m, whole.top_m, 0.021);
  EXPECT_EQ(views_without_foreground(s.cameras, s.frames.observations), "camera 2 ('cam2')");
}

TEST(VisualHull, IsEmptyWithoutForeground) {
  init_test::RenderedScene s = scene("cmu_01_01_forward_jumps.bvh", 300, 2);
  for (cv::Mat& fg : s.frames.foreground) fg.setTo(0);
  EXPECT_EQ(carve_visual_hull(s.cameras, s.frames.observations).voxels, 0);
  EXPECT_EQ(largest_foreground_blob(s.frames.observations[0]).pixels, 0);
  EXPECT_EQ(views_without_foreground(s.cameras, s.frames.observations), "camera 1 ('cam1'), camera 2 ('cam2')");
  EXPECT_THROW(carve_visual_hull(std::span(s.cameras).first(1), std::span(s.frames.observations).first(1)), Error);
}

// Foreground over the whole of every image (a background learned wrong): the hull fills the
// volume the cameras share, and its fine grid grows coarser rather than holding billions of voxels.
TEST(VisualHull, ForegroundEverywhereStaysWithinTheGridBounds) {
  init_test::RenderedScene s = scene("cmu_01_01_forward_jumps.bvh", 300, 4);
  for (cv::Mat& fg : s.frames.foreground) fg.setTo(255);
  const VisualHull hull = carve_visual_hull(s.cameras, s.frames.observations);
  EXPECT_GT(hull.voxels, 0);
  EXPECT_GT(hull.voxel_m, VisualHullOptions{}.voxel_m);
  EXPECT_LE(hull.voxels, VisualHullOptions::kMaxFineVoxels);
}

// One view: the blob's bottom on the floor gives the place, its top the height.
TEST(VisualHull, PlacesOneViewsBlobOnTheFloor) {
  const init_test::RenderedScene s = scene("cmu_60_12_salsa_lead_scaled.bvh", 800, 1);
  const ForegroundBlob blob = largest_foreground_blob(s.frames.observations[0]);
  ASSERT_GT(blob.pixels, 0);
  const BlobOnFloor standing = blob_on_floor(s.cameras[0], blob);
  ASSERT_TRUE(standing.on_floor);
  const glm::dvec3 pelvis = s.markers[0];
  std::cout << "blob on the floor at (" << standing.location.x << ", " << standing.location.z << "), pelvis (" << pelvis.x << ", "
            << pelvis.z << "); top " << standing.top_m << " against the head top " << s.markers[14].y << "\n";
  // The bottom of the blob is the nearer foot: within a foot's length of the pelvis.
  EXPECT_LT(glm::length(glm::dvec2(standing.location.x - pelvis.x, standing.location.z - pelvis.z)), 0.3);
  EXPECT_NEAR(standing.top_m, s.markers[14].y, 0.06);
}

}  // namespace
}  // namespace hypotrack
