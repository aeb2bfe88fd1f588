// The SIMD intersection the Embree callback runs must equal the scalar reference bit for bit,
// for every instruction set the callback is compiled for.
#include "render/embree/intersect_simd.hpp"

#include <gtest/gtest.h>

#include <bit>
#include <limits>
#include <random>

#pragma GCC diagnostic ignored "-Wpsabi"

namespace hypotrack {
namespace {

constexpr int kMaxLanes = 8;
using Kernel = void (*)(const PrimitiveParams&, const float (*o)[kMaxLanes], const float (*d)[kMaxLanes],
                        const float* t_max, const int* active, int* found, float* t, int* region);

template <int W>
__attribute__((always_inline)) inline void run_lanes(const PrimitiveParams& prim, const float (*o)[kMaxLanes],
                                                     const float (*d)[kMaxLanes], const float* t_max,
                                                     const int* active, int* found, float* t, int* region) {
  using S = simd::Lanes<W>;
  typename S::vf vo[3], vd[3], vt_max, vt{};
  typename S::vi vregion{}, vactive;
  for (int l = 0; l < W; ++l) {
    for (int i = 0; i < 3; ++i) vo[i][l] = o[i][l], vd[i][l] = d[i][l];
    vt_max[l] = t_max[l];
    vactive[l] = active[l];
  }
  const typename S::vi vfound = S::intersect(prim, vo, vd, vt_max, vactive, vt, vregion);
  for (int l = 0; l < W; ++l) found[l] = vfound[l], t[l] = vt[l], region[l] = vregion[l];
}

#define KERNEL(NAME, W, TARGET)                                                                                  \
  TARGET void NAME(const PrimitiveParams& prim, const float (*o)[kMaxLanes], const float (*d)[kMaxLanes],      \
                   const float* t_max, const int* active, int* found, float* t, int* region) {                 \
    run_lanes<W>(prim, o, d, t_max, active, found, t, region);                                                 \
  }
KERNEL(lanes4, 4, )
KERNEL(lanes4_avx2, 4, __attribute__((target("avx2"))))
KERNEL(lanes8_avx2, 8, __attribute__((target("avx2"))))   // the Embree callback's width on AVX2

void check(Kernel kernel, int W) {
  std::mt19937 rng(2024);
  std::uniform_real_distribution<float> unit(-1.0f, 1.0f), pos(0.02f, 0.4f);
  std::uniform_int_distribution<int> kind(0, 2), div(1, 9), coin(0, 7);
  long hits = 0, rays = 0;
  for (int trial = 0; trial < 64000 / W; ++trial) {
    PrimitiveParams prim{static_cast<std::uint32_t>(kind(rng)), static_cast<std::uint32_t>(div(rng)),
                         static_cast<std::uint32_t>(div(rng)), 0, {pos(rng), pos(rng)}, 0.3f + pos(rng) * 3, pos(rng) * 3};
    for (int batch = 0; batch < 64; ++batch) {
      float o[3][kMaxLanes], d[3][kMaxLanes], t_max[kMaxLanes], t[kMaxLanes];
      int active[kMaxLanes], found[kMaxLanes], region[kMaxLanes];
      for (int l = 0; l < W; ++l) {
        // Rays from around the primitive aimed near it; some axis-aligned, some from inside.
        const bool inside = coin(rng) == 0;
        for (int i = 0; i < 3; ++i) o[i][l] = inside ? unit(rng) * 0.05f : unit(rng) * 1.5f;
        o[2][l] += prim.length * 0.5f;
        for (int i = 0; i < 3; ++i) d[i][l] = -o[i][l] + unit(rng) * 0.3f;
        d[2][l] += prim.length * 0.5f;
        if (coin(rng) == 1) d[2][l] = 0.0f;
        if (coin(rng) == 2) d[0][l] = d[1][l] = 0.0f;
        t_max[l] = coin(rng) == 3 ? unit(rng) + 1.0f : std::numeric_limits<float>::infinity();
        active[l] = coin(rng) == 4 ? 0 : -1;
      }
      kernel(prim, o, d, t_max, active, found, t, region);
      for (int l = 0; l < W; ++l) {
        if (active[l] == 0) {
          ASSERT_EQ(found[l], 0);
          continue;
        }
        const float lo[3] = {o[0][l], o[1][l], o[2][l]}, ld[3] = {d[0][l], d[1][l], d[2][l]};
        PrimitiveHit hit{};
        const bool ref = intersect_primitive(prim, lo, ld, t_max[l], hit);
        ++rays;
        ASSERT_EQ(found[l] != 0, ref) << "trial " << trial << " kind " << prim.kind;
        if (!ref) continue;
        ++hits;
        ASSERT_EQ(std::bit_cast<std::uint32_t>(t[l]), std::bit_cast<std::uint32_t>(hit.t)) << "trial " << trial;
        ASSERT_EQ(static_cast<std::uint32_t>(region[l]), hit.region) << "trial " << trial << " kind " << prim.kind;
      }
    }
  }
  EXPECT_GT(hits, rays / 5);
}

TEST(IntersectSimd, FourLanes) { check(lanes4, 4); }
TEST(IntersectSimd, FourLanesAvx2) {
  if (!__builtin_cpu_supports("avx2")) GTEST_SKIP() << "no AVX2";
  check(lanes4_avx2, 4);
}
TEST(IntersectSimd, EightLanesAvx2) {
  if (!__builtin_cpu_supports("avx2")) GTEST_SKIP() << "no AVX2";
  check(lanes8_avx2, 8);
}

}  // namespace
}  // namespace hypotrack
