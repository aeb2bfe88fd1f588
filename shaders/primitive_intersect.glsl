// Exact ray / primitive intersection and surface regions: a line-for-line transcription of
// include/hypotrack/render/primitive_intersect.hpp (the CPU reference). Every arithmetic
// variable is `precise` (SPIR-V NoContraction: no FMA fusion), parentheses fix the evaluation
// order, atan2 is the same polynomial and min/max are explicit selects, so that both backends
// label every pixel alike up to the device's division and square-root rounding.
#ifndef HYPOTRACK_PRIMITIVE_INTERSECT_GLSL
#define HYPOTRACK_PRIMITIVE_INTERSECT_GLSL

#extension GL_EXT_control_flow_attributes : require

#include "kernel_types.glsl"

const uint KIND_CONE = 0u;
const uint KIND_ELLIPSOID = 1u;
const uint KIND_BOX = 2u;

float select_min(float a, float b) { return a < b ? a : b; }
float select_max(float a, float b) { return a > b ? a : b; }

// atan2(y, x) / 2π wrapped to [0, 1).
float turns_of(float y, float x) {
  precise float ax = x < 0.0 ? -x : x;
  precise float ay = y < 0.0 ? -y : y;
  precise float mx = ax > ay ? ax : ay;
  precise float mn = ax > ay ? ay : ax;
  if (mx == 0.0) return 0.0;
  precise float r = mn / mx;
  precise float s = r * r;
  precise float p = -0.01172120;
  p = (p * s) + 0.05265332;
  p = (p * s) + -0.11643287;
  p = (p * s) + 0.19354346;
  p = (p * s) + -0.33262347;
  p = (p * s) + 0.99997726;
  precise float a = p * r;
  if (ay > ax) a = 1.57079637 - a;
  if (x < 0.0) a = 3.14159274 - a;
  precise float turns = a * 0.159154937;
  if (y < 0.0) turns = 1.0 - turns;
  return turns;
}

uint side_region(PrimitiveParams prim, float x, float y, float z) {
  int L = int(prim.l_divisions);
  int T = int(prim.theta_divisions);
  precise float lf = (z / prim.len) * float(L);
  int l_index = lf < 0.0 ? 0 : int(lf);
  if (l_index > L - 1) l_index = L - 1;
  precise float tf = turns_of(y, x) * float(T);
  int t_index = int(tf);
  if (t_index > T - 1) t_index = T - 1;
  return uint((l_index * T) + t_index);
}

bool quadratic_roots(float A, float B, float C, out float t0, out float t1) {
  t0 = 0.0;
  t1 = 0.0;
  precise float disc = (B * B) - (A * C);
  if (!(disc >= 0.0)) return false;
  precise float sq = sqrt(disc);
  precise float q = B < 0.0 ? (sq - B) : (-B - sq);
  if (q == 0.0) return false;
  precise float ra = q / A;
  precise float rb = C / q;
  t0 = select_min(ra, rb);
  t1 = select_max(ra, rb);
  return true;
}

// Surfaces of a hit: the side (its region follows from the part-space hit point) or a cap.
const uint SURFACE_SIDE = 0u;
const uint SURFACE_CAP0 = 1u;   // z = 0: region l·θ
const uint SURFACE_CAP1 = 2u;   // z = length: region l·θ + 1

// The reference's intersect_primitive, one function per kind, so that a kernel can loop over
// the parts of one kind at a time: on a SIMD CPU device (lavapipe) both sides of every branch
// run under a mask, so one function with all three kinds would cost all three. Instead of the
// region, each candidate records its surface and hit point (the same floats the reference
// derives the region from); region_of() turns the final one into the region.
// First hit with 0 < t < best; updates (best, surface, hit) and returns true, else leaves them.
bool intersect_cone(PrimitiveParams prim, vec3 origin, vec3 dir, inout float best, inout uint surface, inout vec3 hit) {
  precise float a = prim.radius0[0];
  precise float b = prim.radius0[1];
  precise float len = prim.len;
  bool found = false;
  precise float k = (prim.taper - 1.0) / len;
  precise float inv_a = 1.0 / a;
  precise float inv_b = 1.0 / b;
  precise float ux = origin[0] * inv_a;
  precise float uy = origin[1] * inv_b;
  precise float vx = dir[0] * inv_a;
  precise float vy = dir[1] * inv_b;
  precise float s0 = 1.0 + (k * origin[2]);
  precise float sd = k * dir[2];
  precise float A = ((vx * vx) + (vy * vy)) - (sd * sd);
  precise float B = ((ux * vx) + (uy * vy)) - (s0 * sd);
  precise float C = ((ux * ux) + (uy * uy)) - (s0 * s0);
  float r[2];
  if (quadratic_roots(A, B, C, r[0], r[1])) {
    [[unroll]] for (int i = 0; i < 2; ++i) {
      precise float t = r[i];
      if (t > 0.0 && t < best) {
        precise float z = origin[2] + (t * dir[2]);
        if (z >= 0.0 && z <= len) {
          precise float x = origin[0] + (t * dir[0]);
          precise float y = origin[1] + (t * dir[1]);
          best = t;
          surface = SURFACE_SIDE;
          hit = vec3(x, y, z);
          found = true;
        }
      }
    }
  }
  if (dir[2] != 0.0) {
    precise float inv_dz = 1.0 / dir[2];
    [[unroll]] for (int c = 0; c < 2; ++c) {
      precise float zc = c == 0 ? 0.0 : len;
      precise float t = (zc - origin[2]) * inv_dz;
      if (t > 0.0 && t < best) {
        precise float x = (origin[0] + (t * dir[0])) * inv_a;
        precise float y = (origin[1] + (t * dir[1])) * inv_b;
        precise float rr = c == 0 ? 1.0 : (prim.taper * prim.taper);
        if (((x * x) + (y * y)) <= rr) {
          best = t;
          surface = c == 0 ? SURFACE_CAP0 : SURFACE_CAP1;
          found = true;
        }
      }
    }
  }
  return found;
}

bool intersect_ellipsoid(PrimitiveParams prim, vec3 origin, vec3 dir, inout float best, inout uint surface,
                         inout vec3 hit) {
  precise float a = prim.radius0[0];
  precise float b = prim.radius0[1];
  precise float len = prim.len;
  bool found = false;
  precise float c = 0.5 * len;
  precise float inv_a = 1.0 / a;
  precise float inv_b = 1.0 / b;
  precise float inv_c = 1.0 / c;
  precise float ux = origin[0] * inv_a;
  precise float uy = origin[1] * inv_b;
  precise float uz = (origin[2] - c) * inv_c;
  precise float vx = dir[0] * inv_a;
  precise float vy = dir[1] * inv_b;
  precise float vz = dir[2] * inv_c;
  precise float A = ((vx * vx) + (vy * vy)) + (vz * vz);
  precise float B = ((ux * vx) + (uy * vy)) + (uz * vz);
  precise float C = (((ux * ux) + (uy * uy)) + (uz * uz)) - 1.0;
  float r[2];
  if (quadratic_roots(A, B, C, r[0], r[1])) {
    [[unroll]] for (int i = 0; i < 2; ++i) {
      precise float t = r[i];
      if (t > 0.0 && t < best) {
        precise float x = origin[0] + (t * dir[0]);
        precise float y = origin[1] + (t * dir[1]);
        precise float z = origin[2] + (t * dir[2]);
        best = t;
        surface = SURFACE_SIDE;
        hit = vec3(x, y, z);
        found = true;
      }
    }
  }
  return found;
}

bool intersect_box(PrimitiveParams prim, vec3 origin, vec3 dir, inout float best, inout uint surface, inout vec3 hit) {
  precise float a = prim.radius0[0];
  precise float b = prim.radius0[1];
  precise float len = prim.len;
  bool found = false;
  float lo[3] = float[3](-a, -b, 0.0);
  float hi[3] = float[3](a, b, len);
  precise float t_in = -3.0e38;
  precise float t_out = 3.0e38;
  int axis_in = -1;
  int axis_out = -1;
  [[unroll]] for (int i = 0; i < 3; ++i) {
    precise float inv_d = 1.0 / dir[i];
    precise float t0 = (lo[i] - origin[i]) * inv_d;
    precise float t1 = (hi[i] - origin[i]) * inv_d;
    precise float tn = select_min(t0, t1);
    precise float tf = select_max(t0, t1);
    if (tn > t_in) { t_in = tn; axis_in = i; }
    if (tf < t_out) { t_out = tf; axis_out = i; }
  }
  if (t_in <= t_out) {
    precise float t = t_in;
    int axis = axis_in;
    bool entering = true;
    if (!(t > 0.0)) { t = t_out; axis = axis_out; entering = false; }
    if (axis >= 0 && t > 0.0 && t < best) {
      precise float x = origin[0] + (t * dir[0]);
      precise float y = origin[1] + (t * dir[1]);
      precise float z = origin[2] + (t * dir[2]);
      best = t;
      if (axis == 2) {
        bool at_zero = entering == (dir[2] > 0.0);
        surface = at_zero ? SURFACE_CAP0 : SURFACE_CAP1;
      } else {
        surface = SURFACE_SIDE;
        hit = vec3(x, y, z);
      }
      found = true;
    }
  }
  return found;
}

uint region_of(PrimitiveParams prim, uint surface, vec3 hit) {
  uint LT = prim.l_divisions * prim.theta_divisions;
  if (surface == SURFACE_SIDE) return side_region(prim, hit.x, hit.y, hit.z);
  return LT + (surface == SURFACE_CAP0 ? 0u : 1u);
}

// Camera-space ray through the centre of pixel (u, v) (pixel_ray in the C++ reference).
void pixel_ray(ViewGpu view, int u, int v, out vec3 o, out vec3 d) {
  precise float x = (float(u) * view.scale_x) + view.offset_x;
  precise float y = (float(v) * view.scale_y) + view.offset_y;
  if (view.orthographic != 0u) {
    o = vec3(x, y, 0.0);
    d = vec3(0.0, 0.0, 1.0);
  } else {
    o = vec3(0.0);
    d = vec3(x, y, 1.0);
  }
}

// ray_to_part: p_part = M · (p_cam, 1), M row-major 3×4, in the reference's summation order.
void ray_to_part(PartInstance inst, vec3 o, vec3 d, out vec3 po, out vec3 pd) {
  [[unroll]] for (int i = 0; i < 3; ++i) {
    int r = 4 * i;
    precise float oi = (((inst.m[r] * o[0]) + (inst.m[r + 1] * o[1])) + (inst.m[r + 2] * o[2])) + inst.m[r + 3];
    precise float di = ((inst.m[r] * d[0]) + (inst.m[r + 1] * d[1])) + (inst.m[r + 2] * d[2]);
    po[i] = oi;
    pd[i] = di;
  }
}

#endif
