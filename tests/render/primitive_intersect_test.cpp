#include "hypotrack/render/primitive_intersect.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

namespace hypotrack {
namespace {

PrimitiveParams make(PrimitiveKind kind, float a, float b, float taper, float length, int L = 4, int T = 8) {
  return PrimitiveParams{static_cast<std::uint32_t>(kind), static_cast<std::uint32_t>(L),
                         static_cast<std::uint32_t>(T), 0, {a, b}, taper, length};
}

bool cast(const PrimitiveParams& p, float ox, float oy, float oz, float dx, float dy, float dz, PrimitiveHit& hit,
          float t_max = 1e30f) {
  const float o[3] = {ox, oy, oz}, d[3] = {dx, dy, dz};
  return intersect_primitive(p, o, d, t_max, hit);
}

TEST(PrimitiveIntersect, TurnsMatchAtan2) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  for (int i = 0; i < 100000; ++i) {
    const float x = u(rng), y = u(rng);
    double ref = std::atan2(double{y}, double{x}) / (2 * std::numbers::pi);
    if (ref < 0) ref += 1;
    double diff = std::abs(detail::turns_of(y, x) - ref);
    diff = std::min(diff, 1.0 - diff);  // the wrap at +x
    ASSERT_LT(diff, 2e-6) << x << " " << y;
  }
  EXPECT_EQ(detail::turns_of(0.0f, 1.0f), 0.0f);
  EXPECT_NEAR(detail::turns_of(1.0f, 0.0f), 0.25f, 1e-6f);
  EXPECT_NEAR(detail::turns_of(0.0f, -1.0f), 0.5f, 1e-6f);
  EXPECT_NEAR(detail::turns_of(-1.0f, 0.0f), 0.75f, 1e-6f);
}

TEST(PrimitiveIntersect, CylinderSideAndCaps) {
  const auto cyl = make(PrimitiveKind::Cone, 0.1f, 0.2f, 1.0f, 1.0f);
  PrimitiveHit hit{};
  ASSERT_TRUE(cast(cyl, 0.5f, 0.0f, 0.6f, -1.0f, 0.0f, 0.0f, hit));
  EXPECT_NEAR(hit.t, 0.4f, 1e-6f);
  EXPECT_EQ(hit.region, 2u * 8u + 0u);  // l = floor(0.6·4) = 2, θ = 0
  ASSERT_TRUE(cast(cyl, 0.0f, 0.5f, 0.1f, 0.0f, -1.0f, 0.0f, hit));  // the y semi-axis is 0.2
  EXPECT_NEAR(hit.t, 0.3f, 1e-6f);
  EXPECT_EQ(hit.region, 0u * 8u + 2u);  // θ = 90° → sector 2 of 8
  ASSERT_TRUE(cast(cyl, 0.0f, 0.0f, -1.0f, 0.0f, 0.0f, 1.0f, hit));
  EXPECT_NEAR(hit.t, 1.0f, 1e-6f);
  EXPECT_EQ(hit.region, 32u);  // cap at z = 0
  ASSERT_TRUE(cast(cyl, 0.05f, 0.0f, 3.0f, 0.0f, 0.0f, -1.0f, hit));
  EXPECT_NEAR(hit.t, 2.0f, 1e-6f);
  EXPECT_EQ(hit.region, 33u);  // cap at z = length
  EXPECT_FALSE(cast(cyl, 0.5f, 0.0f, 1.5f, -1.0f, 0.0f, 0.0f, hit));  // above the top
  EXPECT_FALSE(cast(cyl, 0.5f, 0.0f, 0.5f, 1.0f, 0.0f, 0.0f, hit));   // pointing away
  EXPECT_FALSE(cast(cyl, 0.5f, 0.0f, 0.5f, -1.0f, 0.0f, 0.0f, hit, 0.3f));  // beyond t_max
  // From inside, the far wall.
  ASSERT_TRUE(cast(cyl, 0.0f, 0.0f, 0.5f, 1.0f, 0.0f, 0.0f, hit));
  EXPECT_NEAR(hit.t, 0.1f, 1e-6f);
}

TEST(PrimitiveIntersect, ConeTapers) {
  const auto cone = make(PrimitiveKind::Cone, 0.2f, 0.2f, 0.5f, 1.0f);
  PrimitiveHit hit{};
  // Radius at z is 0.2·(1 − 0.5 z): 0.15 at z = 0.5, 0.1 at the top.
  ASSERT_TRUE(cast(cone, 1.0f, 0.0f, 0.5f, -1.0f, 0.0f, 0.0f, hit));
  EXPECT_NEAR(hit.t, 0.85f, 1e-6f);
  ASSERT_TRUE(cast(cone, 1.0f, 0.0f, 0.999f, -1.0f, 0.0f, 0.0f, hit));
  EXPECT_NEAR(hit.t, 1.0f - 0.2f * (1.0f - 0.5f * 0.999f), 1e-5f);
  EXPECT_TRUE(cast(cone, 0.09f, 0.0f, 2.0f, 0.0f, 0.0f, -1.0f, hit));
  EXPECT_EQ(hit.region, 33u);
  // Outside the small cap, the ray goes down the slanted side.
  ASSERT_TRUE(cast(cone, 0.12f, 0.0f, 2.0f, 0.0f, 0.0f, -1.0f, hit));
  EXPECT_NEAR(hit.t, 2.0f - 0.8f, 1e-5f);  // 0.2·(1 − 0.5 z) = 0.12 at z = 0.8
  EXPECT_EQ(hit.region, 3u * 8u);
}

TEST(PrimitiveIntersect, EllipsoidAndSphere) {
  const auto sphere = make(PrimitiveKind::Ellipsoid, 0.2f, 0.2f, 1.0f, 0.4f);
  PrimitiveHit hit{};
  ASSERT_TRUE(cast(sphere, 0.0f, 0.0f, -1.0f, 0.0f, 0.0f, 1.0f, hit));
  EXPECT_NEAR(hit.t, 1.0f, 1e-6f);
  EXPECT_EQ(hit.region / 8u, 0u);
  ASSERT_TRUE(cast(sphere, -1.0f, 0.0f, 0.3f, 1.0f, 0.0f, 0.0f, hit));
  EXPECT_NEAR(hit.t, 1.0f - std::sqrt(0.04f - 0.01f), 1e-6f);
  EXPECT_EQ(hit.region, 3u * 8u + 4u);  // z = 0.3 → l = 3 of 4; θ = 180° → sector 4
  EXPECT_FALSE(cast(sphere, 0.21f, 0.0f, -1.0f, 0.0f, 0.0f, 1.0f, hit));
}

TEST(PrimitiveIntersect, BoxFacesAndCaps) {
  const auto box = make(PrimitiveKind::Box, 0.1f, 0.2f, 1.0f, 0.5f, 2, 4);
  PrimitiveHit hit{};
  ASSERT_TRUE(cast(box, 1.0f, 0.05f, 0.3f, -1.0f, 0.0f, 0.0f, hit));
  EXPECT_NEAR(hit.t, 0.9f, 1e-6f);
  EXPECT_EQ(hit.region, 1u * 4u + 0u);
  ASSERT_TRUE(cast(box, 0.0f, -1.0f, 0.1f, 0.0f, 1.0f, 0.0f, hit));
  EXPECT_NEAR(hit.t, 0.8f, 1e-6f);
  EXPECT_EQ(hit.region, 0u * 4u + 3u);  // θ = 270°
  ASSERT_TRUE(cast(box, 0.0f, 0.0f, -1.0f, 0.0f, 0.0f, 1.0f, hit));
  EXPECT_EQ(hit.region, 8u);
  ASSERT_TRUE(cast(box, 0.0f, 0.0f, 2.0f, 0.0f, 0.0f, -1.0f, hit));
  EXPECT_NEAR(hit.t, 1.5f, 1e-6f);
  EXPECT_EQ(hit.region, 9u);
  ASSERT_TRUE(cast(box, 0.0f, 0.0f, 0.25f, 0.0f, 0.0f, 1.0f, hit));  // inside: exit through the top
  EXPECT_NEAR(hit.t, 0.25f, 1e-6f);
  EXPECT_EQ(hit.region, 9u);
  EXPECT_FALSE(cast(box, 0.2f, 0.0f, -1.0f, 0.0f, 0.0f, 1.0f, hit));
}

TEST(PrimitiveIntersect, RegionsAdvanceAroundTheAxis) {
  const auto cyl = make(PrimitiveKind::Cone, 0.1f, 0.1f, 1.0f, 1.0f, 4, 8);
  for (int k = 0; k < 8; ++k) {
    const double theta = (k + 0.5) * 2 * std::numbers::pi / 8;
    const float cx = static_cast<float>(std::cos(theta)), cy = static_cast<float>(std::sin(theta));
    PrimitiveHit hit{};
    ASSERT_TRUE(cast(cyl, 2 * cx, 2 * cy, 0.9f, -cx, -cy, 0.0f, hit));
    EXPECT_EQ(hit.region, 3u * 8u + static_cast<std::uint32_t>(k));
  }
}

TEST(PrimitiveIntersect, PixelRayAndPartTransform) {
  const ViewParams view{0.01f, -0.5f, 0.02f, -0.25f, 0, 100, 50, 0};
  float o[3], d[3];
  pixel_ray(view, 10, 5, o, d);
  EXPECT_FLOAT_EQ(d[0], 10 * 0.01f - 0.5f);
  EXPECT_FLOAT_EQ(d[1], 5 * 0.02f - 0.25f);
  EXPECT_EQ(d[2], 1.0f);
  EXPECT_EQ(o[0], 0.0f);
  // Translation by (1, 2, 3) and a swap of x and y.
  const float m[12] = {0, 1, 0, 1, 1, 0, 0, 2, 0, 0, 1, 3};
  float po[3], pd[3];
  ray_to_part(m, o, d, po, pd);
  EXPECT_EQ(po[0], 1.0f);
  EXPECT_EQ(po[2], 3.0f);
  EXPECT_EQ(pd[0], d[1]);
  EXPECT_EQ(pd[1], d[0]);
  EXPECT_EQ(pd[2], 1.0f);
}

}  // namespace
}  // namespace hypotrack
