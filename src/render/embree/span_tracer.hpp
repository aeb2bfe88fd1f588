#pragma once
// The Embree backend's caster for bodies of up to kMaxDirectParts parts, which needs no Embree
// scene and no packets. Per band of kBand rows, each part's footprint gives its span of columns
// on every row (footprint_span's hull and margin, one vector lane per row); the part's pixel rays
// go through the W-lane intersection (8 lanes on AVX2, else 4) in groups of W neighbouring
// pixels of a row placed inside the span, and the nearest hit (on equal t the lower part, the
// order-independent form of "strictly nearer replaces") is kept in the item's label and depth
// rows. Groups along a row follow a narrow limb: 4×4 tiles across one left more than half their
// lanes idle and a third of their eight-lane groups without a hit. Parts go nearest box first,
// and a group whose every pixel already holds a hit nearer than the part's box is skipped.
#include <algorithm>
#include <cstdint>
#include <cstring>
#include <limits>

#include "hypotrack/render/batch_setup.hpp"
#include "render/embree/intersect_simd.hpp"

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wpsabi"

namespace hypotrack::span_tracer {

constexpr int kBand = 8;              // rows per band: one lane of the span vectors per row
constexpr int kMaxDirectParts = 64;   // above this the backend traces through Embree's BVH

// What one call traces: ROI rows [row0, row1) of one item into its label/depth rows (stride
// roi.width()), from per-column and per-row pixel_ray coordinates. Only the parts whose bit is
// set in `parts` are traced; with `over` false the rows start as background, with it true they
// already hold a render of other parts (a shared layer, embree_renderer.cpp) that these parts
// are traced over, as if all had been traced together.
struct Job {
  const PreparedBatch* prepared;
  const simd::PrimitiveConstants* constants;   // [part]
  std::size_t item;
  Roi roi;
  int row0, row1;
  const float* xs;
  const float* ys;
  std::uint32_t* labels;
  float* depth;
  std::uint64_t parts = ~std::uint64_t{0};
  bool over = false;
};

namespace detail {

#define HT_INLINE __attribute__((always_inline)) inline

typedef float v8f __attribute__((vector_size(32)));
typedef std::int32_t v8i __attribute__((vector_size(32)));

struct Spans {
  std::int32_t x0[kBand], x1[kBand];   // columns [x0, x1) per row of the band, x1 <= x0 when none
};

// Per row v of [ty, ty + kBand): footprint_span's pixels of row v within [lo_x, hi_x), by the
// edges' slopes (edge_slopes) instead of a division, so widened by kSlack more for their rounding.
HT_INLINE void band_spans(const Footprint& f, const float* slopes, int ty, int lo_x, int hi_x, Spans& out) {
  const v8f y = static_cast<float>(ty) + v8f{0.5f, 1.5f, 2.5f, 3.5f, 4.5f, 5.5f, 6.5f, 7.5f};
  v8f lo = 3.0e38f - v8f{}, hi = -3.0e38f - v8f{};
  for (int k = 0; k < 8; ++k) {
    const float ax = f.xy[2 * k], ay = f.xy[2 * k + 1];
    const float bx = f.xy[(2 * k + 2) % 16], by = f.xy[(2 * k + 3) % 16];
    const v8i in = (y >= std::min(ay, by)) & (y <= std::max(ay, by));
    // A horizontal edge spans both its ends on its row.
    const v8f x_lo = ay == by ? std::min(ax, bx) - v8f{} : ax + (y - ay) * slopes[k];
    const v8f x_hi = ay == by ? std::max(ax, bx) - v8f{} : x_lo;
    lo = (in & (x_lo < lo)) ? x_lo : lo;
    hi = (in & (x_hi > hi)) ? x_hi : hi;
  }
  constexpr float kFar = 16777216.0f, kSlack = 1.0f / 64.0f;
  v8f a = ((lo - 0.5f) - kSpanMargin) - kSlack, b = ((hi - 0.5f) + kSpanMargin) + kSlack;
  a = a < -kFar ? -kFar - v8f{} : a;
  a = a > kFar ? kFar - v8f{} : a;
  b = b < -kFar ? -kFar - v8f{} : b;
  b = b > kFar ? kFar - v8f{} : b;
  // ceil(a) and floor(b) + 1 by truncation, exact within ±2^24 (a comparison's true is −1).
  const v8i ta = __builtin_convertvector(a, v8i), tb = __builtin_convertvector(b, v8i);
  v8i x0 = ta - (__builtin_convertvector(ta, v8f) < a);
  v8i x1 = (tb + (__builtin_convertvector(tb, v8f) > b)) + 1;
  x0 = x0 < lo_x ? lo_x - v8i{} : x0;
  x1 = x1 > hi_x ? hi_x - v8i{} : x1;
  x1 = lo <= hi ? x1 : x0;
  std::memcpy(out.x0, &x0, sizeof x0);
  std::memcpy(out.x1, &x1, sizeof x1);
}

// Pixels [g, g + W) of one row (labels, depth, xs at g) through one part. With kPerspective
// every ray starts at the camera centre, whose part-space origin is `centre`; else the rays are
// orthographic, origin (x, y, 0) and direction (0, 0, 1). The ray and hit arithmetic is the
// Embree callback's (intersect_lanes), lane by lane the scalar reference's.
template <int W, bool kPerspective>
HT_INLINE void shade(const PrimitiveParams& prim, const simd::PrimitiveConstants& pc, const float* m,
                     const float* centre, std::int32_t label_part, float z_near, float y,
                     typename simd::Lanes<W>::vi active, const float* xs, std::uint32_t* labels, float* depth) {
  using S = simd::Lanes<W>;
  using vf = typename S::vf;
  using vi = typename S::vi;
  const vi label = simd::load<vi>(labels);
  const vf t_now = simd::load<vf>(depth);
  const vi hit = label != S::splati(0);   // background: label 0, depth 0
  // Every pixel nearer than anything of this part: it cannot change them.
  if (S::bits(~active | (hit & (t_now < S::splat(z_near)))) == (1u << W) - 1) return;
  const vf tfar = S::sel(hit, t_now, S::splat(std::numeric_limits<float>::infinity()));
  // This part wins a tie against a hit of a higher part (label >> 16 is part + 1, below 2^15 here).
  const vi tie_wins = hit & (S::splati(label_part) < (label >> 16));
  const vf t_max = S::hit_limit(tfar, tie_wins);
  const vf x = simd::load<vf>(xs);
  vf pd[3];
  vf t;
  vi region;
  vi found;
  if constexpr (kPerspective) {
    const vf d[3] = {x, S::splat(y), S::splat(1.0f)};
    S::direction_to_part(m, d, pd);
    found = S::intersect(prim, pc, centre, pd, t_max, active, t, region);
  } else {
    const vf o[3] = {x, S::splat(y), S::splat(0.0f)};
    const vf d[3] = {S::splat(0.0f), S::splat(0.0f), S::splat(1.0f)};
    vf po[3];
    S::point_to_part(m, o, po);
    S::direction_to_part(m, d, pd);
    found = S::intersect(prim, pc, po, pd, t_max, active, t, region);
  }
  if (!S::any(found)) return;
  simd::store(depth, S::sel(found, t, t_now));
  simd::store(labels, S::sel(found, region + static_cast<std::int32_t>(prim.label_base), label));
}

}  // namespace detail

template <int W, bool kPerspective>
HT_INLINE void trace(const Job& job) {
  using S = simd::Lanes<W>;
  using vi = typename S::vi;
  using namespace detail;
  const PreparedBatch& prepared = *job.prepared;
  const Roi& roi = job.roi;
  const int P = prepared.parts, aw = roi.width();
  const PartInstance* parts = prepared.instances.data() + job.item * P;
  const Footprint* footprints = prepared.footprints.data() + job.item * P;
  const CameraBox* boxes = prepared.boxes.data() + job.item * P;
  float slopes[kMaxDirectParts][8];
  float centres[kMaxDirectParts][3];
  const auto traced = [&](int p) { return ((job.parts >> p) & 1u) != 0 && parts[p].x0 < parts[p].x1; };
  for (int p = 0; p < P; ++p) {
    if (!traced(p)) continue;
    const Footprint& f = footprints[p];
    for (int k = 0; k < 8; ++k) {
      const float ay = f.xy[2 * k + 1], by = f.xy[(2 * k + 3) % 16];
      slopes[p][k] = ay == by ? 0.0f : (f.xy[(2 * k + 2) % 16] - f.xy[2 * k]) / (by - ay);
    }
    const float* m = parts[p].camera_to_part;
    for (int r = 0; r < 3; ++r)   // the camera centre (0, 0, 0) in part space, as ray_to_part
      centres[p][r] = (((m[4 * r] * 0.0f) + (m[4 * r + 1] * 0.0f)) + (m[4 * r + 2] * 0.0f)) + m[4 * r + 3];
  }
  // A ROI narrower than W: lanes past its right edge are inactive and go through a padded copy.
  const bool narrow = aw < W;
  vi narrow_active;
  for (int l = 0; l < W; ++l) narrow_active[l] = l < aw ? -1 : 0;
  Spans spans[kMaxDirectParts];
  int order[kMaxDirectParts];
  for (int ty = job.row0; ty < job.row1; ty += kBand) {
    const int ny = std::min(kBand, job.row1 - ty);
    const std::size_t band_at = static_cast<std::size_t>(ty - roi.y0) * aw;
    if (!job.over) {
      std::fill_n(job.labels + band_at, static_cast<std::size_t>(ny) * aw, kBackgroundLabel);
      std::fill_n(job.depth + band_at, static_cast<std::size_t>(ny) * aw, 0.0f);
    }
    // The parts with a span in the band, in ascending order of their nearest camera depth.
    int n = 0;
    for (int p = 0; p < P; ++p) {
      const PartInstance& part = parts[p];
      if (!(traced(p) && part.y0 < ty + ny && ty < part.y1)) continue;
      band_spans(footprints[p], slopes[p], ty, part.x0, part.x1, spans[p]);
      bool any = false;
      for (int r = 0; r < ny; ++r) any |= spans[p].x0[r] < spans[p].x1[r];
      if (!any) continue;
      int k = n++;
      for (; k > 0 && boxes[p].lo[2] < boxes[order[k - 1]].lo[2]; --k) order[k] = order[k - 1];
      order[k] = p;
    }
    for (int k = 0; k < n; ++k) {
      const int p = order[k];
      const PrimitiveParams& prim = prepared.primitives[p];
      const simd::PrimitiveConstants& pc = job.constants[p];
      const float* m = parts[p].camera_to_part;
      const std::int32_t label_part = p + 1;
      const float z_near = boxes[p].lo[2];
      for (int r = 0; r < ny; ++r) {
        // Columns from the ROI's left edge.
        const int a = spans[p].x0[r] - roi.x0, b = spans[p].x1[r] - roi.x0;
        if (b <= a) continue;
        const float y = job.ys[ty + r - roi.y0];
        std::uint32_t* labels = job.labels + band_at + static_cast<std::size_t>(r) * aw;
        float* depth = job.depth + band_at + static_cast<std::size_t>(r) * aw;
        if (narrow) {
          alignas(32) std::uint32_t l[W] = {};
          alignas(32) float d[W] = {}, x[W];
          std::copy_n(labels, aw, l);
          std::copy_n(depth, aw, d);
          for (int i = 0; i < W; ++i) x[i] = job.xs[std::min(i, aw - 1)];
          shade<W, kPerspective>(prim, pc, m, centres[p], label_part, z_near, y, narrow_active, x, l, d);
          std::copy_n(l, aw, labels);
          std::copy_n(d, aw, depth);
          continue;
        }
        // Groups of W from a, the last one ending at b (overlapping the one before: a pixel a
        // part already hit is not hit again by it), or at W if b is nearer the ROI's left edge.
        const int last = std::max(b, W) - W;
        for (int x = a; x < b; x += W) {
          const int g = std::min(x, last);
          shade<W, kPerspective>(prim, pc, m, centres[p], label_part, z_near, y, S::splati(-1), job.xs + g,
                                 labels + g, depth + g);
        }
      }
    }
  }
}

#undef HT_INLINE

}  // namespace hypotrack::span_tracer

#pragma GCC diagnostic pop
