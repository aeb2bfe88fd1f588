// fit_pose_to_markers, the oracle of `eval --oracle`: the walk's own markers recovered from a
// wrong start, and, with the spine held at another frame, a fit no worse than the truth's own DOFs.
#include "hypotrack/track/marker_fit.hpp"

#include <gtest/gtest.h>

#include "hypotrack/track/tracker.hpp"
#include "hypotrack/util/error.hpp"
#include "track_fixtures.hpp"

namespace hypotrack::track_test {
namespace {

std::vector<glm::dvec3> markers_of(const Walk& walk, const PoseSpace& pose, std::span<const double> params) {
  std::vector<double> frame(pose.base.size());
  pose.to_frame(params, frame);
  return humaneva_markers(walk.bvh.skeleton, walk.body, frame);
}

TEST(MarkerFit, RecoversAPoseOfTheSpaceFromAWrongStart) {
  const Walk walk;
  const PoseSpace pose = roberts22_pose_space(walk.body, walk.bvh.motion.frame(700));
  std::vector<double> truth(static_cast<std::size_t>(pose.size()));
  pose.from_frame(walk.bvh.motion.frame(700), truth);
  std::vector<double> start = truth;
  for (std::size_t d = 0; d < start.size(); ++d) start[d] += (d % 2 ? 4.0 : -4.0);   // degrees, or inches for the root
  const auto target = markers_of(walk, pose, truth);
  const double before = mpjpe_mm(markers_of(walk, pose, start), target);
  const double after = mpjpe_mm(markers_of(walk, pose, fit_pose_to_markers(walk.bvh.skeleton, walk.body, pose, target, start)), target);
  std::cout << "marker fit: " << before << " mm from the start, " << after << " mm after\n";
  EXPECT_GT(before, 50.0);
  EXPECT_LT(after, 0.1);
}

TEST(MarkerFit, DoesNoWorseThanTheTruthsOwnDofsWithTheSpineElsewhere) {
  const Walk walk;
  const PoseSpace pose = roberts22_pose_space(walk.body, walk.bvh.motion.frame(600));   // spine, wrists... of frame 600
  std::vector<double> own(static_cast<std::size_t>(pose.size()));
  pose.from_frame(walk.bvh.motion.frame(660), own);
  const auto target = humaneva_markers(walk.bvh.skeleton, walk.body, walk.bvh.motion.frame(660));
  const double unfitted = mpjpe_mm(markers_of(walk, pose, own), target);
  const double fitted = mpjpe_mm(markers_of(walk, pose, fit_pose_to_markers(walk.bvh.skeleton, walk.body, pose, target, own)), target);
  std::cout << "frame 660 over frame 600's other channels: " << unfitted << " mm with its own 22 DOFs, " << fitted << " fitted\n";
  EXPECT_LT(fitted, 0.5 * unfitted);
}

TEST(MarkerFit, RejectsBadInput) {
  const Walk walk;
  const std::vector<glm::dvec3> target(15);
  EXPECT_THROW(fit_pose_to_markers(walk.bvh.skeleton, walk.body, walk.pose, target, std::vector<double>(3)), Error);
  EXPECT_THROW(fit_pose_to_markers(walk.bvh.skeleton, walk.body, walk.pose, std::vector<glm::dvec3>(4), walk.params(0)), Error);
  MarkerFitOptions o;
  o.iterations = 0;
  EXPECT_THROW(o.validate(), Error);
}

}  // namespace
}  // namespace hypotrack::track_test
