#version 460
// One workgroup per (hypothesis, view) of a chunk: it ray-casts the item's region of interest,
// then reduces it (on a CPU device REDUCE is false and the host reduces the scratch instead).
// Keeping a whole item in one workgroup keeps its scratch hot in cache (lavapipe) and lets
// every reduction finish in shared memory with no cross-workgroup atomics; a batch has
// thousands of items, enough to fill any device. docs/vulkan.md explains the design.
//   1. render, part by part (parts outermost): each part visits only its footprint's span on
//      each row of its screen bounds within the ROI, and every pixel there keeps the hit if it is
//      strictly nearer than the depth stored so far (first hit per pixel centre). Parts
//      outermost means a part's transform and primitive are loaded once per invocation rather
//      than once per pixel, and parts are visited kind by kind, so each loop body holds one
//      primitive kind only: a SIMD CPU device (lavapipe) runs both sides of every branch under a
//      mask, but leaves a loop as soon as every lane is done.
//   2. reduce, each ROI row between the ends of the parts' footprint spans on it (recorded
//      during the render): silhouette sums (per-invocation registers, one shared atomic each at
//      the end), outline from the 4-neighbours in the scratch, per-group colour histograms
//      (integer atomics, in shared memory when they fit, else global) with a shared list of the
//      bins each item occupies, and per-group pixel counts (summed from the listed bins when
//      there are histograms, else shared atomics).
//   3. Bhattacharyya per group from the integer counts of the listed bins, summed in fixed point
//      (order-free, so deterministic); atomicExchange(…, 0) leaves the global scratch zeroed for
//      the next chunk.
#extension GL_GOOGLE_include_directive : require

#include "kernel_types.glsl"
#include "primitive_intersect.glsl"

// Invocations per workgroup (a power of two, 8 to 1024): 64 on a GPU, one subgroup (8) on
// lavapipe, more for the largest ROIs, whose loops would otherwise exceed lavapipe's
// per-invocation loop budget (vulkan_renderer.cpp).
layout(local_size_x_id = 4) in;
layout(constant_id = 0) const uint GROUP_CAP = 64;        // ≥ group count
layout(constant_id = 1) const uint SHARED_HIST_WORDS = 1; // group count × 1152 when FLAG_SHARED_HIST
layout(constant_id = 2) const uint BIN_LIST_CAP = 1;      // occupied (group, bin) pairs kept for the Bhattacharyya pass
layout(constant_id = 3) const uint ROW_CAP = 1;           // ≥ ROI height when FLAG_ROW_SPANS
// false: render only, the host reduces the (label, depth) scratch (CPU devices, vulkan_renderer.cpp).
layout(constant_id = 5) const bool REDUCE = true;

layout(push_constant) uniform Params {
  uint item_count;
  uint parts;
  uint groups;
  uint flags;
  uint result_stride;   // RESULT_HEADER + 2 · groups
  uint pad0, pad1, pad2;
} params;

// Read-only data comes through uniform texel buffers: a CPU device (lavapipe) turns every
// storage-buffer access into a per-lane scalar loop with a bounds check, but a texel fetch into
// one vector gather. The structures are RGBA32UI texels (kernel_types.glsl has the loaders).
layout(binding = 0) uniform usamplerBuffer primitive_texels;   // 2 texels per PrimitiveParams
layout(binding = 1) uniform usamplerBuffer instance_texels;    // 4 texels per PartInstance
layout(binding = 2) uniform usamplerBuffer footprint_texels;   // 4 texels per Footprint
layout(binding = 3) uniform usamplerBuffer item_texels;        // 2 texels per ItemGpu
layout(binding = 4) uniform usamplerBuffer view_texels;        // 2 texels per ViewGpu
layout(binding = 5) uniform usamplerBuffer pixels;             // R32UI packed observation pixels
layout(binding = 6) uniform usamplerBuffer region_table;       // R32UI: [P] region base, then group of each dense region
layout(binding = 7) uniform usamplerBuffer sqrt_reference;     // R32UI: float bits
// Per ROI pixel: (label, bits of the nearest depth so far; background stays +inf), a storage
// texel buffer: a CPU device (lavapipe) turns imageLoad into one vector gather (a storage-buffer
// load is a per-lane loop), and one access moves both words.
layout(binding = 8, rg32ui) uniform coherent uimageBuffer surface;
layout(std430, binding = 9) coherent buffer Histograms { uint histograms[]; };
layout(std430, binding = 10) writeonly buffer Results { uint results[]; };

shared uint s_group_pixels[GROUP_CAP];
shared uint s_bc[GROUP_CAP];
shared uint s_stats[8];                // model, outline, fg, bg, edge; carries of fg, bg, edge
shared uint s_hist[SHARED_HIST_WORDS];
shared uint s_bin_count;               // occupied (group, bin) pairs seen, even beyond the list's capacity
shared uint s_bins[BIN_LIST_CAP];      // group · 1152 + bin of each, in the order first seen
shared int s_row_lo[ROW_CAP];          // per ROI row: the union of the parts' footprint spans,
shared int s_row_hi[ROW_CAP];          // outside which the row is background

const uint WG = gl_WorkGroupSize.x;
// Invocations sit in tiles of COLS × ROWS pixels, lid at (lid % COLS, lid / COLS): four across,
// so that a SIMD device's 8 lanes (lavapipe on AVX2) cover two rows of four pixels and a narrow
// limb's span (3–6 pixels at 160×120) fills them; vulkan_renderer.cpp's kTileCols matches.
const int COLS = 4;
const int ROWS = int(WG) / COLS;       // rows walked at once

uint group_of_label(uint label) {
  uint part = (label >> 16) - 1u;
  uint dense = texelFetch(region_table, int(part)).x + (label & 0xFFFFu);
  return texelFetch(region_table, int(params.parts + dense)).x;
}

// The CPU backends compute the same terms in src/render/bhattacharyya_fixed.hpp: change both together.
uint bc_fixed(uint count, uint n, uint bin_index) {
  precise float term = sqrt(float(count) / float(n)) * uintBitsToFloat(texelFetch(sqrt_reference, int(bin_index)).x);
  return uint((term * BC_SCALE) + 0.5);
}

void main() {
  const uint item = gl_WorkGroupID.x;
  const uint lid = gl_LocalInvocationIndex;
  const ItemGpu it = load_item(item_texels, item);
  const ViewGpu view = load_view(view_texels, it.view);
  const int rw = it.x1 - it.x0;
  const int rh = it.y1 - it.y0;
  const uint area = uint(max(rw, 0) * max(rh, 0));
  const uint G = params.groups;
  const bool shared_hist = (params.flags & FLAG_SHARED_HIST) != 0u;
  const bool want_hist = (params.flags & FLAG_HISTOGRAMS) != 0u;
  const uint hist_base = item * G * COLOUR_BINS;

  const bool row_spans = REDUCE && (params.flags & FLAG_ROW_SPANS) != 0u;
  if (REDUCE) {
    for (uint g = lid; g < G; g += WG) {
      s_group_pixels[g] = 0u;
      s_bc[g] = 0u;
    }
    if (lid < 8u) s_stats[lid] = 0u;
    if (lid == 0u) s_bin_count = 0u;
    if (shared_hist)
      for (uint j = lid; j < G * COLOUR_BINS; j += WG) s_hist[j] = 0u;
    if (row_spans)
      for (int r = int(lid); r < rh; r += int(WG)) {
        s_row_lo[r] = rw;
        s_row_hi[r] = 0;
      }
  }

  // ---- 1. render ------------------------------------------------------------------------
  // Every loop over pixels walks ROWS rows at a time with the invocation's fixed place in an
  // COLS × ROWS tile (lid % COLS across, lid / COLS down): no per-pixel integer division (scalarised on
  // CPU devices). The host zero-fills the scratch before the dispatch (vkCmdFillBuffer): zero
  // is background at the largest depth (DEPTH_KEY), one pass over the ROI fewer against
  // lavapipe's loop budget.
  const int lx0 = int(lid & uint(COLS - 1)), ly0 = int(lid / uint(COLS));   // COLS a power of two
  memoryBarrierShared();
  barrier();
  uint kind_mask[3] = uint[3](0u, 0u, 0u);
  for (uint p = 0u; p < params.parts; ++p) {
    const uint kind = texelFetch(primitive_texels, int(2u * p)).x;
    [[unroll]] for (uint k = 0u; k < 3u; ++k) kind_mask[k] |= kind == k ? (1u << p) : 0u;
  }
  const bool ortho = view.orthographic != 0u;
  [[unroll]] for (uint kind = 0u; kind < 3u; ++kind) {
    for (uint mask = kind_mask[kind]; mask != 0u; mask &= mask - 1u) {
      const uint p = uint(findLSB(mask));
      const PartInstance inst = load_instance(instance_texels, it.instance_base + p);
      const PrimitiveParams prim = load_primitive(primitive_texels, p);
      const vec2[8] footprint = load_footprint(footprint_texels, it.instance_base + p);
      // The part's screen bounds within the ROI: rows of 8 pixels, each row anchored at the
      // start of the part's footprint on it, so that a slanted limb costs its width, not its
      // bounds' (empty spans give empty loops).
      const int bx0 = max(inst.x0, it.x0) - it.x0;
      const int by0 = max(inst.y0, it.y0) - it.y0;
      const int bx1 = min(inst.x1, it.x1) - it.x0;
      const int by1 = min(inst.y1, it.y1) - it.y0;
      // Each pixel has one owner, the invocation at (px mod COLS, py mod ROWS) of the tile grid,
      // whatever the part: no barrier between parts (on lavapipe each barrier switches all the
      // workgroup's coroutines). The rows and columns walked are still those of the part's span,
      // so a span of w pixels costs ceil(w / COLS) passes as when anchored at its start.
      // Both loops test at the bottom: lavapipe leaves a loop only at its end, when no lane is
      // left, so a `for` whose last lanes finish runs one more, fully masked pass of its body
      // (here a whole intersection per row) before it exits; the guarding `if` masks the lanes
      // whose range is empty. 0.78× the CPU time at 160×120 (docs/performance.md).
      int py = by0 + ((ly0 - by0) & (ROWS - 1));
      if (py < by1) do {
        const ivec2 span = footprint_span(footprint, it.y0 + py);
        const int sx0 = max(bx0, span.x - it.x0);
        const int sx1 = min(bx1, span.y - it.x0);
        if (row_spans && lx0 == 0 && sx0 < sx1) {
          atomicMin(s_row_lo[py], sx0);
          atomicMax(s_row_hi[py], sx1);
        }
        int px = sx0 + ((lx0 - sx0) & (COLS - 1));
        if (px < sx1) do {
          const uint pixel = it.label_base + uint(py * rw + px);
          vec3 co, cd;
          pixel_ray(view, it.x0 + px, it.y0 + py, co, cd);
          vec3 o, d;
          if (ortho) {
            ray_to_part(inst, co, cd, o, d);
          } else {
            // Perspective rays start at the camera centre with d.z = 1: the reference's products
            // are exact there (primitive_intersect.hpp ray_to_part), so this shortcut is identical.
            o = vec3(inst.m[3], inst.m[7], inst.m[11]);
            [[unroll]] for (int i = 0; i < 3; ++i) {
              precise float di = ((inst.m[4 * i] * cd[0]) + (inst.m[4 * i + 1] * cd[1])) + inst.m[4 * i + 2];
              d[i] = di;
            }
          }
          const uvec2 stored = imageLoad(surface, int(pixel)).xy;
          float best = uintBitsToFloat(stored.y ^ DEPTH_KEY);
          // Equal depths go to the lower part (docs/rendering.md §3). Parts run kind by kind, so
          // a higher part may be stored already (a cone before the head's ellipsoid): this part
          // then wins a tie, by the next float up as t_max, as Embree's callback does.
          if (kind != KIND_CONE && (stored.x >> 16u) > p + 1u) best = uintBitsToFloat(floatBitsToUint(best) + 1u);
          uint surface_index = 0u;
          vec3 hit_point = vec3(0.0);
          bool hit;
          if (kind == KIND_CONE)
            hit = intersect_cone(prim, o, d, best, surface_index, hit_point);
          else if (kind == KIND_ELLIPSOID)
            hit = intersect_ellipsoid(prim, o, d, best, surface_index, hit_point);
          else
            hit = intersect_box(prim, o, d, best, surface_index, hit_point);
          if (hit)
            imageStore(surface, int(pixel),
                       uvec4(prim.label_base + region_of(prim, surface_index, hit_point), floatBitsToUint(best) ^ DEPTH_KEY, 0u, 0u));
          px += COLS;
        } while (px < sx1);
        py += ROWS;
      } while (py < by1);
    }
  }
  if (!REDUCE) return;
  memoryBarrierImage();
  memoryBarrierBuffer();
  barrier();

  // ---- 2. reduce ------------------------------------------------------------------------
  const bool observed = (params.flags & FLAG_OBSERVATION) != 0u;
  const bool edges = (params.flags & FLAG_EDGES) != 0u;
  uint my_model = 0u, my_outline = 0u, my_fg = 0u, my_bg = 0u, my_edge = 0u;
  // Only where some part's footprint reaches: the rest of the row was never hit.
  for (int ly = ly0; ly < rh; ly += ROWS)
  for (int lx = (row_spans ? s_row_lo[ly] : 0) + lx0, lx_end = row_spans ? s_row_hi[ly] : rw; lx < lx_end; lx += COLS) {
    const uint i = uint(ly * rw + lx);
    const uint label = imageLoad(surface, int(it.label_base + i)).x;
    if (label == 0u) continue;
    // Outside the ROI is background (the ROI bounds every part), and so is outside the image.
    const int at = int(it.label_base + i);
    const bool outline = lx == 0 || lx == rw - 1 || ly == 0 || ly == rh - 1 ||
                         imageLoad(surface, at - 1).x == 0u || imageLoad(surface, at + 1).x == 0u ||
                         imageLoad(surface, at - rw).x == 0u || imageLoad(surface, at + rw).x == 0u;
    my_model += 1u;
    uint bin = 0u;
    if (observed) {
      const uint packed = texelFetch(pixels, int(view.pixel_offset + uint((it.y0 + ly) * view.width + it.x0 + lx))).x;
      bin = packed & BIN_MASK;
      const uint fg = (packed >> 11u) & 0xFFu;
      my_fg += fg;
      my_bg += 255u - fg;
      if (outline && edges) my_edge += packed >> 19u;
    }
    if (outline) my_outline += 1u;
    const uint g = group_of_label(label);
    if (g != NO_GROUP) {
      // With histograms, a group's pixel count is the sum of its bins (2b): one atomic per
      // occupied bin instead of one per pixel.
      if (!want_hist) atomicAdd(s_group_pixels[g], 1u);
      if (want_hist) {
        const uint key = g * COLOUR_BINS + bin;
        const uint before = shared_hist ? atomicAdd(s_hist[key], 1u) : atomicAdd(histograms[hist_base + key], 1u);
        if (before == 0u) {
          const uint slot = atomicAdd(s_bin_count, 1u);
          if (slot < BIN_LIST_CAP) s_bins[slot] = key;
        }
      }
    }
  }
  if (my_model != 0u) {
    atomicAdd(s_stats[0], my_model);
    atomicAdd(s_stats[1], my_outline);
    // The foreground, background and edge sums reach 255 × ROI pixels, past 32 bits for the
    // largest ROIs: each add that wraps carries one into the high word (order-free, exact).
    const uint mine[3] = uint[3](my_fg, my_bg, my_edge);
    [[unroll]] for (int k = 0; k < 3; ++k) {
      const uint before = atomicAdd(s_stats[2 + k], mine[k]);
      if (before + mine[k] < before) atomicAdd(s_stats[5 + k], 1u);
    }
  }
  memoryBarrierShared();
  memoryBarrierImage();
  memoryBarrierBuffer();
  barrier();

  // ---- 2b. group pixel counts from the histograms ---------------------------------------
  const uint listed = s_bin_count;
  if (want_hist) {
    if (listed <= BIN_LIST_CAP) {
      for (uint j = lid; j < listed; j += WG) {
        const uint key = s_bins[j];
        atomicAdd(s_group_pixels[key / COLOUR_BINS], shared_hist ? s_hist[key] : histograms[hist_base + key]);
      }
    } else {
      for (uint j = lid; j < G * COLOUR_BINS; j += WG) {
        const uint c = shared_hist ? s_hist[j] : histograms[hist_base + j];
        if (c != 0u) atomicAdd(s_group_pixels[j / COLOUR_BINS], c);
      }
    }
    memoryBarrierShared();
    barrier();
  }

  // ---- 3. Bhattacharyya -----------------------------------------------------------------
  // Each occupied bin once: from the list of first-seen bins when it held them all (a few
  // hundred entries, against thousands of ROI pixels), else from the pixels, where
  // atomicExchange(…, 0) gives a bin's count to its first pixel only. Without histogram output
  // both leave the global scratch zeroed for the next chunk.
  if ((params.flags & FLAG_REFERENCE) != 0u) {
    const bool keep = (params.flags & FLAG_KEEP_HIST) != 0u;
    if (listed <= BIN_LIST_CAP) {
      for (uint j = lid; j < listed; j += WG) {
        const uint key = s_bins[j];
        const uint g = key / COLOUR_BINS;
        const uint c = shared_hist ? s_hist[key]
                       : keep      ? histograms[hist_base + key]
                                   : atomicExchange(histograms[hist_base + key], 0u);
        atomicAdd(s_bc[g], bc_fixed(c, s_group_pixels[g], key));
      }
    } else if (shared_hist || keep) {
      for (uint j = lid; j < G * COLOUR_BINS; j += WG) {
        const uint c = shared_hist ? s_hist[j] : histograms[hist_base + j];
        if (c != 0u) atomicAdd(s_bc[j / COLOUR_BINS], bc_fixed(c, s_group_pixels[j / COLOUR_BINS], j));
      }
    } else {
      for (int ly = ly0; ly < rh; ly += ROWS)
      for (int lx = (row_spans ? s_row_lo[ly] : 0) + lx0, lx_end = row_spans ? s_row_hi[ly] : rw; lx < lx_end; lx += COLS) {
        const uint i = uint(ly * rw + lx);
        const uint label = imageLoad(surface, int(it.label_base + i)).x;
        if (label == 0u) continue;
        const uint g = group_of_label(label);
        if (g == NO_GROUP) continue;
        const uint bin = texelFetch(pixels, int(view.pixel_offset + uint((it.y0 + ly) * view.width + it.x0 + lx))).x & BIN_MASK;
        const uint c = atomicExchange(histograms[hist_base + g * COLOUR_BINS + bin], 0u);
        if (c != 0u) atomicAdd(s_bc[g], bc_fixed(c, s_group_pixels[g], g * COLOUR_BINS + bin));
      }
    }
  }
  if (shared_hist && (params.flags & FLAG_KEEP_HIST) != 0u)
    for (uint j = lid; j < G * COLOUR_BINS; j += WG) histograms[hist_base + j] = s_hist[j];
  memoryBarrierShared();
  barrier();

  const uint rbase = item * params.result_stride;
  if (lid < 8u) results[rbase + lid] = s_stats[lid];
  for (uint g = lid; g < G; g += WG) {
    results[rbase + RESULT_HEADER + g] = s_group_pixels[g];
    results[rbase + RESULT_HEADER + G + g] = s_bc[g];
  }
}
