// The 8-lane AVX2 intersection of the Embree callback (per-lane origins, and one origin shared by
// every lane as for perspective rays) must equal the scalar reference bit for bit.
#include <gtest/gtest.h>

#include <bit>
#include <limits>
#include <random>

#include "render/embree/intersect_simd.hpp"

#pragma GCC diagnostic ignored "-Wpsabi"

namespace hypotrack {
namespace {

constexpr int kLanes = 8;
using S = simd::Lanes<kLanes>;

struct Rays {
  float o[3][kLanes], d[3][kLanes], t_max[kLanes];
  int active[kLanes];
};
struct Hits {
  float t[kLanes];
  int found[kLanes], region[kLanes];
};

__attribute__((target("avx2"))) void run(const PrimitiveParams& prim, const Rays& in, bool shared_origin, Hits& out) {
  S::vf vo[3], vd[3], vt_max, vt{};
  S::vi vregion{}, vactive;
  for (int l = 0; l < kLanes; ++l) {
    for (int i = 0; i < 3; ++i) vo[i][l] = in.o[i][l], vd[i][l] = in.d[i][l];
    vt_max[l] = in.t_max[l];
    vactive[l] = in.active[l];
  }
  S::vi vfound;
  if (shared_origin) {
    const float o[3] = {in.o[0][0], in.o[1][0], in.o[2][0]};
    vfound = S::intersect(prim, o, vd, vt_max, vactive, vt, vregion);
  } else {
    vfound = S::intersect(prim, vo, vd, vt_max, vactive, vt, vregion);
  }
  for (int l = 0; l < kLanes; ++l) out.found[l] = vfound[l], out.t[l] = vt[l], out.region[l] = vregion[l];
}

void check(bool shared_origin) {
  std::mt19937 rng(shared_origin ? 77 : 2024);
  std::uniform_real_distribution<float> unit(-1.0f, 1.0f), pos(0.02f, 0.4f);
  std::uniform_int_distribution<int> kind(0, 2), div(1, 9), coin(0, 7);
  long hits = 0, rays = 0;
  for (int trial = 0; trial < 8000; ++trial) {
    PrimitiveParams prim{static_cast<std::uint32_t>(kind(rng)), static_cast<std::uint32_t>(div(rng)),
                         static_cast<std::uint32_t>(div(rng)), 0, {pos(rng), pos(rng)}, 0.3f + pos(rng) * 3, pos(rng) * 3};
    for (int batch = 0; batch < 64; ++batch) {
      Rays in;
      Hits out;
      const bool inside = coin(rng) == 0;
      for (int l = 0; l < kLanes; ++l) {
        // Rays from around the primitive aimed near it; some axis-aligned, some from inside.
        if (l == 0 || !shared_origin) {
          const bool in_l = shared_origin ? inside : coin(rng) == 0;
          for (int i = 0; i < 3; ++i) in.o[i][l] = in_l ? unit(rng) * 0.05f : unit(rng) * 1.5f;
          in.o[2][l] += prim.length * 0.5f;
          if (coin(rng) == 5) in.o[0][l] = 0.0f;
          if (coin(rng) == 6) in.o[1][l] = -0.0f;
        } else {
          for (int i = 0; i < 3; ++i) in.o[i][l] = in.o[i][0];
        }
        for (int i = 0; i < 3; ++i) in.d[i][l] = -in.o[i][l] + unit(rng) * 0.3f;
        in.d[2][l] += prim.length * 0.5f;
        if (coin(rng) == 1) in.d[2][l] = 0.0f;
        if (coin(rng) == 2) in.d[0][l] = in.d[1][l] = 0.0f;
        in.t_max[l] = coin(rng) == 3 ? unit(rng) + 1.0f : std::numeric_limits<float>::infinity();
        in.active[l] = coin(rng) == 4 ? 0 : -1;
      }
      run(prim, in, shared_origin, out);
      for (int l = 0; l < kLanes; ++l) {
        if (in.active[l] == 0) {
          ASSERT_EQ(out.found[l], 0);
          continue;
        }
        const float lo[3] = {in.o[0][l], in.o[1][l], in.o[2][l]}, ld[3] = {in.d[0][l], in.d[1][l], in.d[2][l]};
        PrimitiveHit hit{};
        const bool ref = intersect_primitive(prim, lo, ld, in.t_max[l], hit);
        ++rays;
        ASSERT_EQ(out.found[l] != 0, ref) << "trial " << trial << " kind " << prim.kind;
        if (!ref) continue;
        ++hits;
        ASSERT_EQ(std::bit_cast<std::uint32_t>(out.t[l]), std::bit_cast<std::uint32_t>(hit.t)) << "trial " << trial;
        ASSERT_EQ(static_cast<std::uint32_t>(out.region[l]), hit.region) << "trial " << trial << " kind " << prim.kind;
      }
    }
  }
  EXPECT_GT(hits, rays / 5);
}

TEST(EmbreeIntersectWide, EightLanesAvx2) {
  if (!__builtin_cpu_supports("avx2")) GTEST_SKIP() << "no AVX2";
  check(false);
}

TEST(EmbreeIntersectWide, EightLanesAvx2SharedOrigin) {
  if (!__builtin_cpu_supports("avx2")) GTEST_SKIP() << "no AVX2";
  check(true);
}

}  // namespace
}  // namespace hypotrack
