// The search space of Roberts' 22 DOFs on the committed 3dsMax walk: steps against half limb
// widths computed by hand from the default body's mapping (data/body/3dsmax.yaml), levels, limits.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <iostream>
#include <numbers>

#include "track/track_fixtures.hpp"
#include "hypotrack/util/error.hpp"

namespace hypotrack {
namespace {

using track_test::Walk;

double degrees(double radians) { return radians * 180.0 / std::numbers::pi; }

// The bone from a joint to its child, in metres, from the file's OFFSETs.
double bone_length(const Skeleton& s, const char* child) {
  return glm::length(s.joints.at(static_cast<std::size_t>(s.find(child))).offset) * s.units.scale;
}

TEST(SearchSpace, StepsAreHalfLimbWidthsOfTheDefaultBody) {
  const Walk w;
  const SearchSpace& s = w.space;
  ASSERT_EQ(s.dims, 22);
  const Skeleton& sk = w.bvh.skeleton;
  // 3dsmax.yaml: upper arm cone radius 0.05 taper 0.8, lower arm 0.04 / 0.75, upper leg 0.08 /
  // 0.65, lower leg 0.055 / 0.7; half width = radius · (1 + taper) / 2 at the middle.
  const double upper_arm = degrees(std::atan(0.05 * 1.8 / 2 / bone_length(sk, "LeftElbow")));
  const double lower_arm = degrees(std::atan(0.04 * 1.75 / 2 / bone_length(sk, "LeftWrist")));
  const double upper_leg = degrees(std::atan(0.08 * 1.65 / 2 / bone_length(sk, "LeftKnee")));
  const double lower_leg = degrees(std::atan(0.055 * 1.7 / 2 / bone_length(sk, "LeftAnkle")));
  for (int d : {6, 7, 8}) EXPECT_NEAR(s.step[d], upper_arm, 1e-9) << s.names[d];
  EXPECT_NEAR(s.step[9], lower_arm, 1e-9);
  for (int d : {14, 15, 16}) EXPECT_NEAR(s.step[d], upper_leg, 1e-9) << s.names[d];
  EXPECT_NEAR(s.step[17], lower_leg, 1e-9);
  EXPECT_NEAR(s.step[21], degrees(std::atan(0.055 * 1.7 / 2 / bone_length(sk, "RightAnkle"))), 1e-9);
  // Root: the torso (cone 0.15 × 0.10, taper 1.1): 0.105 m of translation, in file units.
  const int torso = w.body.find("torso");
  const double torso_length = w.body.parts[static_cast<std::size_t>(torso)].primitive.length;
  for (int d : {0, 1, 2}) EXPECT_NEAR(s.step[d] * sk.units.scale, 0.10 * 2.1 / 2, 1e-12);
  for (int d : {3, 4, 5}) EXPECT_NEAR(s.step[d], degrees(std::atan(0.105 / torso_length)), 1e-9);
  std::cout << "steps: root " << s.step[0] * sk.units.scale << " m, " << s.step[3] << " deg; shoulder " << upper_arm
            << " deg, elbow " << lower_arm << " deg, hip " << upper_leg << " deg, knee " << lower_leg << " deg\n";
  // Roberts' figure: an upper arm step near ten degrees for a limb about 0.28 m long.
  EXPECT_GT(upper_arm, 7.0);
  EXPECT_LT(upper_arm, 12.0);
}

TEST(SearchSpace, LevelsRunDownTheTreeAndLimitsComeFromThePoseSpace) {
  const Walk w;
  const SearchSpace& s = w.space;
  const std::vector<std::vector<int>> levels{{0, 1, 2},    {3, 4, 5},    {6, 7, 8},    {9},  {10, 11, 12},
                                             {13},         {14, 15, 16}, {17},         {18, 19, 20}, {21}};
  EXPECT_EQ(s.levels, levels);
  for (int d = 0; d < s.dims; ++d) {
    EXPECT_EQ(s.lower[static_cast<std::size_t>(d)], w.pose.dofs[static_cast<std::size_t>(d)].lower);
    EXPECT_EQ(s.upper[static_cast<std::size_t>(d)], w.pose.dofs[static_cast<std::size_t>(d)].upper);
  }
  EXPECT_EQ(s.names[9], "LeftElbow.hinge");
  EXPECT_EQ(s.lower[9], -10.0);
  EXPECT_EQ(s.upper[9], 160.0);
  std::vector<double> x(22, 1e9);
  s.clamp(x);
  EXPECT_TRUE(s.inside(x));
  EXPECT_EQ(x[9], 160.0);
}

// An optimiser's move past an angle's limit is the same pose a turn away: wrapped into the
// limits where a turn lands inside them, clamped only where none does.
TEST(SearchSpace, ClampWrapsAnglesBeforeClamping) {
  SearchSpace s;
  s.dims = 2;
  s.names = {"CC_Base_R_Thigh.Zrotation", "Hips.Xposition"};
  s.lower = {-240.0, -10.0};
  s.upper = {-120.0, 10.0};
  s.step = {1.0, 1.0};
  s.levels = {{0, 1}};
  s.angular = {true, false};
  s.validate();
  std::vector<double> x{179.69, 370.0, 0.0, -370.0};   // two vectors back to back
  s.clamp(x);
  EXPECT_NEAR(x[0], -180.31, 1e-9);
  EXPECT_EQ(x[1], 10.0);
  EXPECT_EQ(x[2], -120.0);   // 0 is no turn from [-240, -120]: clamped
  EXPECT_EQ(x[3], -10.0);
  EXPECT_EQ(s.clamped(0, -550.0), -190.0);
  EXPECT_EQ(s.clamped(0, -610.0), -240.0);   // two turns overshoot, one falls short
  s.angular.clear();   // no angles: plain clamping
  x = {179.69, 0.0};
  s.clamp(x);
  EXPECT_EQ(x[0], -120.0);
}

TEST(SearchSpace, ValidateNamesTheBadField) {
  const Walk w;
  SearchSpace s = w.space;
  s.step[7] = 0.0;
  EXPECT_THAT([&] { s.validate(); }, ::testing::ThrowsMessage<Error>(::testing::HasSubstr(s.names[7] + " has step 0")));
  s = w.space;
  s.levels[3].push_back(4);
  EXPECT_THAT([&] { s.validate(); }, ::testing::ThrowsMessage<Error>(::testing::HasSubstr("in 2 levels")));
  s = w.space;
  s.lower.pop_back();
  EXPECT_THAT([&] { s.validate(); }, ::testing::ThrowsMessage<Error>(::testing::HasSubstr("lower/upper")));
}

}  // namespace
}  // namespace hypotrack
