// init without keypoints on synthetic frames of known poses: the primitive body of another
// skeleton family rendered in a ring of views through the real observation pipeline
// (likelihood/synthetic), the pose library drawn from the other motions of data/mocap (the
// motion shown is held out of it).
#include "hypotrack/init/silhouette_init.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "hypotrack/init/pose_library.hpp"
#include "hypotrack/util/error.hpp"
#include "init/init_scene.hpp"

namespace hypotrack {
namespace {

namespace fs = std::filesystem;

// Motion `file` at `frame`, `views` cameras, 160×120 (the person about 100 pixels tall, as the
// tracker works on 320×240 images of a person twice as far), so that a test takes seconds.
init_test::RenderedScene scene(const std::string& file, int frame, int views) {
  return init_test::rendered_scene(file, frame, views, 160, 120);
}

// data/mocap's motions but `held_out`.
std::vector<fs::path> other_motions(const std::string& held_out) {
  std::vector<fs::path> out;
  for (const fs::path& m : default_pose_motions())
    if (m.filename() != held_out) out.push_back(m);
  return out;
}

using init_test::found_markers;
using init_test::mpjpe_mm;

TEST(PoseLibrary, IsSomeHundredsOfPosesFacingForward) {
  const BvhFile& t = template_skeleton();
  const BodyModel body = build_body_model(t.skeleton);
  const PoseSpace space = roberts22_pose_space(body, t.motion.values);
  const std::vector<LibraryPose> library = build_pose_library(t.skeleton, body, space, default_pose_motions());
  std::cout << library.size() << " poses\n";
  EXPECT_GT(library.size(), 50u);
  EXPECT_LT(library.size(), 600u);
  // The left hip on +X, within 37° (the template's rigid torso fits a twisted one's hips and
  // shoulders halfway), and the pelvis over the origin.
  std::vector<double> frame(t.motion.values.size());
  std::size_t forward = 0;
  for (const LibraryPose& p : library) {
    space.to_frame(p.params, frame);
    const std::vector<glm::dvec3> m = humaneva_markers(t.skeleton, body, frame);
    const glm::dvec3 hips = m[1] - m[2];
    if (hips.x > 0.8 * glm::length(glm::dvec2(hips.x, hips.z))) ++forward;
    EXPECT_LT(glm::length(glm::dvec2(m[0].x, m[0].z)), 0.05) << p.motion << " frame " << p.frame;
  }
  EXPECT_GE(forward, library.size() * 95 / 100);
}

// Measured: jumps@300 56 mm, salsa@800 91 mm, heights 2 and 3 cm short; silhouettes alone leave
// the limbs' front–back and left–right ambiguous, so the bound is loose, but a wrong facing or
// place is 200 mm and more.
TEST(InitialiseFromSilhouettes, FindsAHeldOutPoseFromFourViews) {
  for (const auto& [file, frame] : {std::pair{"cmu_01_01_forward_jumps.bvh", 300}, std::pair{"cmu_60_12_salsa_lead_scaled.bvh", 800}}) {
    init_test::RenderedScene s = scene(file, frame, 4);
    InitOptions options;
    options.pose_motions = other_motions(file);
    const InitResult r = initialise_from_silhouettes(*s.renderer, s.cameras, s.frames.observations, LikelihoodConfig{}, options);
    const double error = mpjpe_mm(found_markers(r), s.markers);
    const double height = stature_m(s.bvh.skeleton, s.body, s.frame);
    std::cout << file << ": MPJPE " << error << " mm, height " << r.height_m << " m against " << height << ", "
              << r.report.at("pose_library").at("poses") << " library poses, " << r.report.at("ms") << " ms\n";
    EXPECT_EQ(r.report.at("method"), "visual hull");
    EXPECT_LT(error, 130.0) << file;
    EXPECT_NEAR(r.height_m, height, 0.06) << file;
  }
}

TEST(InitialiseFromSilhouettes, NamesTheViewsWithoutForeground) {
  init_test::RenderedScene s = scene("cmu_01_01_forward_jumps.bvh", 300, 2);
  for (cv::Mat& fg : s.frames.foreground) fg.setTo(0);
  try {
    initialise_from_silhouettes(*s.renderer, s.cameras, s.frames.observations, LikelihoodConfig{}, InitOptions{});
    FAIL() << "no error";
  } catch (const PersonNotSeen& e) {
    EXPECT_STREQ(e.what(), "init: no foreground in camera 1 ('cam1'), camera 2 ('cam2')");
  }
}

}  // namespace
}  // namespace hypotrack
