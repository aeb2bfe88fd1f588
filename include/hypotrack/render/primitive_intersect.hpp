#pragma once
// Exact ray / primitive intersection and surface-region lookup, shared by every backend.
//
// This file is the reference that shaders/ transcribes line for line, so that the CPU and GPU
// backends label the same pixels the same way. Rules that keep the two bit-compatible:
//  - float only, IEEE operations (+ − × ÷ sqrt, comparisons); every expression is written in
//    its evaluation order with explicit parentheses. Divisions by a radius, a half-length or a
//    direction component are multiplications by its reciprocal (computed once, then reused:
//    a division costs several multiplications on CPUs and GPUs alike). GLSL must mark these variables `precise`
//    (no FMA contraction); C++ is compiled without FMA contraction (x86-64 baseline, ISO mode).
//  - no library functions whose rounding differs between libm and GLSL (atan2, min/max on
//    NaN): atan2 is the polynomial turns_of() below; min/max are explicit ternaries.
//  - candidate surfaces are tried in a fixed order and a later one wins only when strictly
//    nearer, so ties resolve identically everywhere.
#include <cmath>
#include <cstdint>

#include "hypotrack/render/batch_setup.hpp"

namespace hypotrack {

struct PrimitiveHit {
  float t;               // ray parameter; camera-space depth for pixel rays (direction z = 1)
  std::uint32_t region;  // atomic region index within the primitive (BodyModel numbering)
};

namespace detail {

inline float select_min(float a, float b) { return a < b ? a : b; }
inline float select_max(float a, float b) { return a > b ? a : b; }

// atan2(y, x) / 2π wrapped to [0, 1): the fraction of a turn from +x towards +y.
// Octant reduction, then atan(r) on [0, 1] by a degree-11 odd minimax polynomial
// (|error| < 1e-5 rad: region boundaries move by less than that, identically on every backend).
inline float turns_of(float y, float x) {
  const float ax = x < 0.0f ? -x : x;
  const float ay = y < 0.0f ? -y : y;
  const float mx = ax > ay ? ax : ay;
  const float mn = ax > ay ? ay : ax;
  if (mx == 0.0f) return 0.0f;
  const float r = mn / mx;
  const float s = r * r;
  float p = -0.01172120f;
  p = (p * s) + 0.05265332f;
  p = (p * s) + -0.11643287f;
  p = (p * s) + 0.19354346f;
  p = (p * s) + -0.33262347f;
  p = (p * s) + 0.99997726f;
  float a = p * r;                                  // atan(mn / mx) in [0, π/4]
  if (ay > ax) a = 1.57079637f - a;                 // π/2 − a
  if (x < 0.0f) a = 3.14159274f - a;                // π − a
  float turns = a * 0.159154937f;                   // a / 2π, in [0, 0.5]
  if (y < 0.0f) turns = 1.0f - turns;               // lower half-plane: (0.5, 1]
  return turns;
}

// Side cell of a point (x, y, z) in part space: l along +z over [0, length], θ around z.
inline std::uint32_t side_region(const PrimitiveParams& prim, float x, float y, float z) {
  const int L = static_cast<int>(prim.l_divisions);
  const int T = static_cast<int>(prim.theta_divisions);
  const float lf = (z / prim.length) * static_cast<float>(L);
  int l_index = lf < 0.0f ? 0 : static_cast<int>(lf);   // truncation = floor for lf >= 0
  if (l_index > L - 1) l_index = L - 1;
  const float tf = turns_of(y, x) * static_cast<float>(T);
  int t_index = static_cast<int>(tf);                     // tf >= 0
  if (t_index > T - 1) t_index = T - 1;
  return static_cast<std::uint32_t>((l_index * T) + t_index);
}

// Real roots of A t² + 2B t + C = 0 in a cancellation-free form; false when none (or A = 0 and
// B = 0). A = 0 with B ≠ 0 gives one finite root in t1 and ±inf in t0, which the range test drops.
inline bool quadratic_roots(float A, float B, float C, float& t0, float& t1) {
  const float disc = (B * B) - (A * C);
  if (!(disc >= 0.0f)) return false;
  const float sq = std::sqrt(disc);
  const float q = B < 0.0f ? (sq - B) : (-B - sq);    // −(B + sign(B)·√disc)
  if (q == 0.0f) return false;
  const float ra = q / A;
  const float rb = C / q;
  t0 = select_min(ra, rb);
  t1 = select_max(ra, rb);
  return true;
}

}  // namespace detail

// First surface hit of the part-space ray origin + t·dir with 0 < t < t_max; fills `hit` and
// returns true, or returns false and leaves `hit` alone.
//
// Surfaces are tried in this order, a later one replacing the best only when strictly nearer:
//   Cone:      side near root, side far root (each valid when 0 ≤ z ≤ length), cap z = 0, cap z = length
//   Ellipsoid: near root, far root
//   Box:       the entry face of the slab test, else (origin inside) the exit face
inline bool intersect_primitive(const PrimitiveParams& prim, const float origin[3], const float dir[3],
                                float t_max, PrimitiveHit& hit) {
  const float a = prim.radius0[0];
  const float b = prim.radius0[1];
  const float len = prim.length;
  const std::uint32_t LT = prim.l_divisions * prim.theta_divisions;
  float best = t_max;
  std::uint32_t region = 0;
  bool found = false;

  if (prim.kind == static_cast<std::uint32_t>(PrimitiveKind::Cone)) {
    // (x / (a s))² + (y / (b s))² = 1 with s(z) = 1 + k z, k = (taper − 1) / length.
    const float k = (prim.taper - 1.0f) / len;
    const float inv_a = 1.0f / a, inv_b = 1.0f / b;
    const float ux = origin[0] * inv_a, uy = origin[1] * inv_b;
    const float vx = dir[0] * inv_a, vy = dir[1] * inv_b;
    const float s0 = 1.0f + (k * origin[2]);
    const float sd = k * dir[2];
    const float A = ((vx * vx) + (vy * vy)) - (sd * sd);
    const float B = ((ux * vx) + (uy * vy)) - (s0 * sd);
    const float C = ((ux * ux) + (uy * uy)) - (s0 * s0);
    float r[2];
    if (detail::quadratic_roots(A, B, C, r[0], r[1])) {
      for (int i = 0; i < 2; ++i) {
        const float t = r[i];
        if (t > 0.0f && t < best) {
          const float z = origin[2] + (t * dir[2]);
          if (z >= 0.0f && z <= len) {
            const float x = origin[0] + (t * dir[0]);
            const float y = origin[1] + (t * dir[1]);
            best = t;
            region = detail::side_region(prim, x, y, z);
            found = true;
          }
        }
      }
    }
    if (dir[2] != 0.0f) {
      const float inv_dz = 1.0f / dir[2];
      for (int c = 0; c < 2; ++c) {
        const float zc = c == 0 ? 0.0f : len;
        const float t = (zc - origin[2]) * inv_dz;
        if (t > 0.0f && t < best) {
          const float x = (origin[0] + (t * dir[0])) * inv_a;
          const float y = (origin[1] + (t * dir[1])) * inv_b;
          const float rr = c == 0 ? 1.0f : (prim.taper * prim.taper);
          if (((x * x) + (y * y)) <= rr) {
            best = t;
            region = LT + static_cast<std::uint32_t>(c);
            found = true;
          }
        }
      }
    }
  } else if (prim.kind == static_cast<std::uint32_t>(PrimitiveKind::Ellipsoid)) {
    const float c = 0.5f * len;
    const float inv_a = 1.0f / a, inv_b = 1.0f / b, inv_c = 1.0f / c;
    const float ux = origin[0] * inv_a, uy = origin[1] * inv_b, uz = (origin[2] - c) * inv_c;
    const float vx = dir[0] * inv_a, vy = dir[1] * inv_b, vz = dir[2] * inv_c;
    const float A = ((vx * vx) + (vy * vy)) + (vz * vz);
    const float B = ((ux * vx) + (uy * vy)) + (uz * vz);
    const float C = (((ux * ux) + (uy * uy)) + (uz * uz)) - 1.0f;
    float r[2];
    if (detail::quadratic_roots(A, B, C, r[0], r[1])) {
      for (int i = 0; i < 2; ++i) {
        const float t = r[i];
        if (t > 0.0f && t < best) {
          const float x = origin[0] + (t * dir[0]);
          const float y = origin[1] + (t * dir[1]);
          const float z = origin[2] + (t * dir[2]);
          best = t;
          region = detail::side_region(prim, x, y, z);
          found = true;
        }
      }
    }
  } else {
    // Box: slab test; the face of the largest entry parameter is the entry face.
    const float lo[3] = {-a, -b, 0.0f};
    const float hi[3] = {a, b, len};
    float t_in = -3.0e38f, t_out = 3.0e38f;
    int axis_in = -1, axis_out = -1;
    for (int i = 0; i < 3; ++i) {
      const float inv_d = 1.0f / dir[i];
      const float t0 = (lo[i] - origin[i]) * inv_d;
      const float t1 = (hi[i] - origin[i]) * inv_d;
      const float tn = detail::select_min(t0, t1);
      const float tf = detail::select_max(t0, t1);
      if (tn > t_in) { t_in = tn; axis_in = i; }
      if (tf < t_out) { t_out = tf; axis_out = i; }
    }
    if (t_in <= t_out) {
      float t = t_in;
      int axis = axis_in;
      bool entering = true;
      if (!(t > 0.0f)) { t = t_out; axis = axis_out; entering = false; }
      if (axis >= 0 && t > 0.0f && t < best) {
        const float x = origin[0] + (t * dir[0]);
        const float y = origin[1] + (t * dir[1]);
        const float z = origin[2] + (t * dir[2]);
        best = t;
        if (axis == 2) {
          // Entering along +z (or leaving along −z) crosses the z = 0 face.
          const bool at_zero = entering == (dir[2] > 0.0f);
          region = LT + (at_zero ? 0u : 1u);
        } else {
          region = detail::side_region(prim, x, y, z);
        }
        found = true;
      }
    }
  }
  if (found) {
    hit.t = best;
    hit.region = region;
  }
  return found;
}

// The part-space ray of a camera-space ray, p_part = M · (p_cam, 1) with M row-major 3×4:
// origin_i = ((M_i0·ox + M_i1·oy) + M_i2·oz) + M_i3, dir_i = (M_i0·dx + M_i1·dy) + M_i2·dz.
// For pixel rays (origin 0 or dz = 1 with dx = dy = 0) these products are exact, so a backend
// may shortcut them (origin = M_i3, or dir = M_i2) with identical results.
inline void ray_to_part(const float m[12], const float o[3], const float d[3], float po[3], float pd[3]) {
  for (int i = 0; i < 3; ++i) {
    const float* row = m + 4 * i;
    po[i] = (((row[0] * o[0]) + (row[1] * o[1])) + (row[2] * o[2])) + row[3];
    pd[i] = ((row[0] * d[0]) + (row[1] * d[1])) + (row[2] * d[2]);
  }
}

// The camera-space ray through the centre of pixel (u, v):
//   x = (float(u) · scale_x) + offset_x,  y = (float(v) · scale_y) + offset_y
// perspective: origin 0, direction (x, y, 1); orthographic: origin (x, y, 0), direction (0, 0, 1).
inline void pixel_ray(const ViewParams& view, int u, int v, float o[3], float d[3]) {
  const float x = (static_cast<float>(u) * view.scale_x) + view.offset_x;
  const float y = (static_cast<float>(v) * view.scale_y) + view.offset_y;
  if (view.orthographic != 0u) {
    o[0] = x; o[1] = y; o[2] = 0.0f;
    d[0] = 0.0f; d[1] = 0.0f; d[2] = 1.0f;
  } else {
    o[0] = 0.0f; o[1] = 0.0f; o[2] = 0.0f;
    d[0] = x; d[1] = y; d[2] = 1.0f;
  }
}

}  // namespace hypotrack
