#pragma once
// W rays at a time through one primitive: the same operations as intersect_primitive
// (render/primitive_intersect.hpp) on SIMD lanes (GCC vector extensions, lowered to whatever
// the target has), so every lane's result is bit-identical to the scalar reference
// (tests/render/intersect_simd_test.cpp checks it on a quarter of a million rays).
// IEEE + − × ÷ sqrt are exact per lane; every branch of the scalar code becomes a select in the
// same order.
#include <immintrin.h>

#include <cstdint>
#include <cstring>
#include <limits>

#include "hypotrack/render/primitive_intersect.hpp"

// Callers must be compiled for targets without FMA (or with -ffp-contract=off): GCC contracts
// a·b + c into a fused multiply-add by default in C++, which rounds differently.

// Everything here is inlined into its caller, so the vector ABI never shows.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wpsabi"

namespace hypotrack::simd {

#define HT_INLINE __attribute__((always_inline)) inline

// Unaligned vector loads and stores.
template <typename T>
HT_INLINE T load(const void* p) {
  T v;
  std::memcpy(&v, p, sizeof v);
  return v;
}

template <typename T>
HT_INLINE void store(void* p, const T& v) {
  std::memcpy(p, &v, sizeof v);
}

// Clang checks a builtin's target feature where it is written, not where it is inlined, so it
// refuses the raw AVX builtins below; it takes the SSE path, which gives the same bits.
#if defined(__clang__)
inline constexpr bool kAvxBuiltins = false;
#else
inline constexpr bool kAvxBuiltins = true;
#endif

// The vector types per width, spelled out: GCC drops a vector_size that depends on a template
// parameter inside a class template.
template <int W>
struct Vectors;
template <>
struct Vectors<4> {
  typedef float vf __attribute__((vector_size(16)));
  typedef std::int32_t vi __attribute__((vector_size(16)));
};
template <>
struct Vectors<8> {
  typedef float vf __attribute__((vector_size(32)));
  typedef std::int32_t vi __attribute__((vector_size(32)));
};

// The per-primitive constants of intersect(), by the scalar reference's float operations: taken
// once per batch by the caller instead of once per call (three divisions on the critical path
// of every 16-ray packet).
struct PrimitiveConstants {
  float inv_a = 0, inv_b = 0;   // 1 / radius0
  float k = 0, taper2 = 0;      // cone: (taper − 1) / length, taper²
  float c = 0, inv_c = 0;       // ellipsoid: the half length and its reciprocal
};

inline PrimitiveConstants primitive_constants(const PrimitiveParams& prim) {
  PrimitiveConstants pc;
  pc.inv_a = 1.0f / prim.radius0[0];
  pc.inv_b = 1.0f / prim.radius0[1];
  pc.k = (prim.taper - 1.0f) / prim.length;
  pc.taper2 = prim.taper * prim.taper;
  pc.c = 0.5f * prim.length;
  pc.inv_c = 1.0f / pc.c;
  return pc;
}

template <int W>
struct Lanes {
  using vf = typename Vectors<W>::vf;
  using vi = typename Vectors<W>::vi;

  // Lanes<8> broadcasts with the raw AVX2 builtins: GCC 12 expands `x - vf{}` of a non-constant
  // x, written outside the AVX2 caller, as a chain of per-lane inserts (5 instructions instead
  // of 1; a tenth of the callback's samples). Clang has no builtins of these names, so it must
  // not see them even in a discarded branch.
  static HT_INLINE vf splat(float x) {
#if !defined(__clang__)
    if constexpr (W == 8 && kAvxBuiltins) {
      typedef float v4f __attribute__((vector_size(16)));
      return __builtin_ia32_vbroadcastss_ps256(v4f{x, 0.0f, 0.0f, 0.0f});
    }
#endif
    return x - vf{};
  }
  static HT_INLINE vi splati(std::int32_t x) {
#if !defined(__clang__)
    if constexpr (W == 8 && kAvxBuiltins) {
      typedef std::int32_t v4i __attribute__((vector_size(16)));
      return reinterpret_cast<vi>(__builtin_ia32_pbroadcastd256(v4i{x, 0, 0, 0}));
    }
#endif
    return x - vi{};
  }
  static HT_INLINE vf sel(vi m, vf a, vf b) { return m ? a : b; }
  static HT_INLINE vi sel(vi m, vi a, vi b) { return m ? a : b; }
  // Bit l set when lane l of the mask is set (sign bits). Lanes<8> uses the raw AVX builtins
  // (the intrinsics' target attribute would refuse to inline here): its callers must be
  // compiled for AVX2.
  static HT_INLINE unsigned bits(vi m) {
    if constexpr (W == 8 && kAvxBuiltins) {
      return static_cast<unsigned>(__builtin_ia32_movmskps256(reinterpret_cast<vf>(m)));
    }
    unsigned r = 0;
    for (int i = 0; i < W; i += 4) {
      __m128 part;
      std::memcpy(&part, reinterpret_cast<const char*>(&m) + 4 * i, sizeof part);
      r |= static_cast<unsigned>(_mm_movemask_ps(part)) << i;
    }
    return r;
  }
  static HT_INLINE bool any(vi m) { return bits(m) != 0; }

  // IEEE square root per lane: one AVX square root for Lanes<8>, else four lanes at a time with
  // SSE (the baseline every clone has).
  static HT_INLINE vf sqrt(vf x) {
    if constexpr (W == 8 && kAvxBuiltins) {
      return __builtin_ia32_sqrtps256(x);
    }
    vf r;
    for (int i = 0; i < W; i += 4) {
      __m128 part;
      std::memcpy(&part, reinterpret_cast<const char*>(&x) + 4 * i, sizeof part);
      part = _mm_sqrt_ps(part);
      std::memcpy(reinterpret_cast<char*>(&r) + 4 * i, &part, sizeof part);
    }
    return r;
  }

  static HT_INLINE vf turns_of(vf y, vf x) {
    const vf zero = splat(0.0f);
    const vf ax = sel(x < zero, -x, x);
    const vf ay = sel(y < zero, -y, y);
    const vf mx = sel(ax > ay, ax, ay);
    const vf mn = sel(ax > ay, ay, ax);
    const vi none = mx == zero;
    const vf r = mn / sel(none, splat(1.0f), mx);
    const vf s = r * r;
    vf p = splat(-0.01172120f);
    p = (p * s) + 0.05265332f;
    p = (p * s) + -0.11643287f;
    p = (p * s) + 0.19354346f;
    p = (p * s) + -0.33262347f;
    p = (p * s) + 0.99997726f;
    vf a = p * r;
    a = sel(ay > ax, splat(1.57079637f) - a, a);
    a = sel(x < zero, splat(3.14159274f) - a, a);
    vf turns = a * 0.159154937f;
    turns = sel(y < zero, splat(1.0f) - turns, turns);
    return sel(none, zero, turns);
  }

  static HT_INLINE vi side_region(const PrimitiveParams& prim, vf x, vf y, vf z) {
    const std::int32_t L = static_cast<std::int32_t>(prim.l_divisions);
    const std::int32_t T = static_cast<std::int32_t>(prim.theta_divisions);
    const vf lf = (z / prim.length) * static_cast<float>(L);
    vi l_index = sel(lf < splat(0.0f), splati(0), __builtin_convertvector(sel(lf < splat(0.0f), splat(0.0f), lf), vi));
    l_index = sel(l_index > splati(L - 1), splati(L - 1), l_index);
    const vf tf = turns_of(y, x) * static_cast<float>(T);
    vi t_index = __builtin_convertvector(tf, vi);
    t_index = sel(t_index > splati(T - 1), splati(T - 1), t_index);
    return (l_index * T) + t_index;
  }

  // Roots as detail::quadratic_roots; `ok` lanes have roots t0 <= t1.
  static HT_INLINE vi quadratic_roots(vf A, vf B, vf C, vf& t0, vf& t1) {
    const vf disc = (B * B) - (A * C);
    vi ok = disc >= splat(0.0f);
    const vf sq = sqrt(sel(ok, disc, splat(0.0f)));
    const vf q = sel(B < splat(0.0f), sq - B, (-B) - sq);
    ok &= q != splat(0.0f);
    const vf safe_q = sel(ok, q, splat(1.0f));
    const vf ra = q / sel(ok, A, splat(1.0f));
    const vf rb = C / safe_q;
    t0 = sel(ra < rb, ra, rb);
    t1 = sel(ra > rb, ra, rb);
    return ok;
  }

  // A scalar as a vector, bit for bit (x − 0 keeps −0, unlike x + 0).
  static HT_INLINE vf vec(float x) { return splat(x); }
  static HT_INLINE vf vec(vf x) { return x; }

  // The t a part's hit must beat in each lane: tfar (positive or inf), or nextafter(tfar, +inf)
  // where the part wins a tie (on equal t the lower part wins).
  static HT_INLINE vf hit_limit(vf tfar, vi tie_wins) {
    const vf inf = splat(std::numeric_limits<float>::infinity());
    const vf next = sel(tfar == inf, tfar, reinterpret_cast<vf>(reinterpret_cast<vi>(tfar) + 1));
    return sel(tie_wins, next, tfar);
  }
  // ray_to_part lane by lane, the same operations: a camera-space point and direction into part
  // space by the part's camera_to_part rows `m`.
  static HT_INLINE void point_to_part(const float* m, const vf o[3], vf po[3]) {
    for (int r = 0; r < 3; ++r) {
      const float* row = m + 4 * r;
      po[r] = (((row[0] * o[0]) + (row[1] * o[1])) + (row[2] * o[2])) + row[3];
    }
  }
  static HT_INLINE void direction_to_part(const float* m, const vf d[3], vf pd[3]) {
    for (int r = 0; r < 3; ++r) {
      const float* row = m + 4 * r;
      pd[r] = ((row[0] * d[0]) + (row[1] * d[1])) + (row[2] * d[2]);
    }
  }

  // Lanes in `active` are intersected; returns the mask of lanes hit, with t and region set there.
  // The origin is per lane (O = vf) or shared by every lane (O = float, e.g. the camera centre of
  // perspective rays): the origin-only terms are then computed once, by the same operations.
  template <typename O>
  static HT_INLINE vi intersect(const PrimitiveParams& prim, const O o[3], const vf d[3], vf t_max, vi active,
                                   vf& t_out, vi& region_out) {
    return intersect(prim, primitive_constants(prim), o, d, t_max, active, t_out, region_out);
  }
  template <typename O>
  static HT_INLINE vi intersect(const PrimitiveParams& prim, const PrimitiveConstants& pc, const O o[3],
                                const vf d[3], vf t_max, vi active, vf& t_out, vi& region_out) {
    const vf zero = splat(0.0f);
    const float a = prim.radius0[0];
    const float b = prim.radius0[1];
    const float len = prim.length;
    const std::int32_t LT = static_cast<std::int32_t>(prim.l_divisions * prim.theta_divisions);
    vf best = t_max;
    vi found = splati(0);
    vi is_side = splati(0);         // the best hit is a side cell, region from (sx, sy, sz)
    vi cap_region = splati(0);      // else this region
    vf sx = zero, sy = zero, sz = zero;

    if (prim.kind == static_cast<std::uint32_t>(PrimitiveKind::Cone)) {
      const float k = pc.k;
      const float inv_a = pc.inv_a, inv_b = pc.inv_b;
      const O ux = o[0] * inv_a, uy = o[1] * inv_b;
      const vf vx = d[0] * inv_a, vy = d[1] * inv_b;
      const O s0 = 1.0f + (k * o[2]);
      const vf sd = k * d[2];
      const vf A = ((vx * vx) + (vy * vy)) - (sd * sd);
      const vf B = ((ux * vx) + (uy * vy)) - (s0 * sd);
      const vf C = vec(((ux * ux) + (uy * uy)) - (s0 * s0));
      vf r[2];
      const vi ok = quadratic_roots(A, B, C, r[0], r[1]) & active;
      if (any(ok)) {
        for (int i = 0; i < 2; ++i) {
          const vf t = r[i];
          const vf z = o[2] + (t * d[2]);
          const vi take = ok & (t > zero) & (t < best) & (z >= zero) & (z <= splat(len));
          const vf x = o[0] + (t * d[0]);
          const vf y = o[1] + (t * d[1]);
          best = sel(take, t, best);
          sx = sel(take, x, sx), sy = sel(take, y, sy), sz = sel(take, z, sz);
          is_side |= take;
          found |= take;
        }
      }
      const vi moving = active & (d[2] != zero);
      if (any(moving)) {
        const vf inv_dz = splat(1.0f) / sel(moving, d[2], splat(1.0f));
        for (int c = 0; c < 2; ++c) {
          const float zc = c == 0 ? 0.0f : len;
          const vf t = (zc - o[2]) * inv_dz;
          const vf x = (o[0] + (t * d[0])) * inv_a;
          const vf y = (o[1] + (t * d[1])) * inv_b;
          const float rr = c == 0 ? 1.0f : pc.taper2;
          const vi take = moving & (t > zero) & (t < best) & (((x * x) + (y * y)) <= splat(rr));
          best = sel(take, t, best);
          is_side &= ~take;
          cap_region = sel(take, splati(LT + c), cap_region);
          found |= take;
        }
      }
    } else if (prim.kind == static_cast<std::uint32_t>(PrimitiveKind::Ellipsoid)) {
      const float c = pc.c;
      const float inv_a = pc.inv_a, inv_b = pc.inv_b, inv_c = pc.inv_c;
      const O ux = o[0] * inv_a, uy = o[1] * inv_b, uz = (o[2] - c) * inv_c;
      const vf vx = d[0] * inv_a, vy = d[1] * inv_b, vz = d[2] * inv_c;
      const vf A = ((vx * vx) + (vy * vy)) + (vz * vz);
      const vf B = ((ux * vx) + (uy * vy)) + (uz * vz);
      const vf C = vec((((ux * ux) + (uy * uy)) + (uz * uz)) - 1.0f);
      vf r[2];
      const vi ok = quadratic_roots(A, B, C, r[0], r[1]) & active;
      if (any(ok)) {
        for (int i = 0; i < 2; ++i) {
          const vf t = r[i];
          const vi take = ok & (t > zero) & (t < best);
          best = sel(take, t, best);
          sx = sel(take, o[0] + (t * d[0]), sx);
          sy = sel(take, o[1] + (t * d[1]), sy);
          sz = sel(take, o[2] + (t * d[2]), sz);
          is_side |= take;
          found |= take;
        }
      }
    } else {
      const float lo[3] = {-a, -b, 0.0f};
      const float hi[3] = {a, b, len};
      vf t_in = splat(-3.0e38f), t_out_box = splat(3.0e38f);
      vi axis_in = splati(-1), axis_out = splati(-1);
      for (int i = 0; i < 3; ++i) {
        const vf inv_d = splat(1.0f) / d[i];
        const vf t0 = (lo[i] - o[i]) * inv_d;
        const vf t1 = (hi[i] - o[i]) * inv_d;
        const vf tn = sel(t0 < t1, t0, t1);
        const vf tf = sel(t0 > t1, t0, t1);
        const vi in = tn > t_in, out = tf < t_out_box;
        t_in = sel(in, tn, t_in);
        axis_in = sel(in, splati(i), axis_in);
        t_out_box = sel(out, tf, t_out_box);
        axis_out = sel(out, splati(i), axis_out);
      }
      const vi entering = t_in > zero;   // else !(t_in > 0): leave through the exit face
      const vf t = sel(entering, t_in, t_out_box);
      const vi axis = sel(entering, axis_in, axis_out);
      const vi take = active & (t_in <= t_out_box) & (axis >= splati(0)) & (t > zero) & (t < best);
      best = sel(take, t, best);
      sx = sel(take, o[0] + (t * d[0]), sx);
      sy = sel(take, o[1] + (t * d[1]), sy);
      sz = sel(take, o[2] + (t * d[2]), sz);
      const vi on_cap = axis == splati(2);
      const vi at_zero = entering == (d[2] > zero);
      is_side |= take & ~on_cap;
      cap_region = sel(take & on_cap, sel(at_zero, splati(LT), splati(LT + 1)), cap_region);
      found |= take;
    }
    if (any(found)) {
      t_out = best;
      region_out = any(is_side) ? sel(is_side, side_region(prim, sx, sy, sz), cap_region) : cap_region;
    }
    return found;
  }

};

#undef HT_INLINE

}  // namespace hypotrack::simd

#pragma GCC diagnostic pop
