#version 460
// One workgroup per (hypothesis, view) of a chunk: it ray-casts the item's region of interest
// tile by tile, then reduces it. Keeping a whole item in one workgroup keeps its label scratch
// hot in cache (lavapipe) and lets every reduction finish in shared memory with no
// cross-workgroup atomics; a batch has thousands of items, enough to fill any device.
//   1. render: 8×8 tiles; the parts whose screen bounds miss a tile are skipped for all of it;
//      first hit per pixel centre → label (and depth) into the ROI-sized scratch.
//   2. reduce: silhouette sums (per-invocation registers, one shared atomic each at the end),
//      outline from the 4-neighbours in the scratch, per-group pixel counts (shared atomics),
//      per-group colour histograms (integer atomics, in shared memory when they fit, else global).
//   3. Bhattacharyya per group from the integer counts, summed in fixed point (order-free, so
//      deterministic): without histogram output, a second pass over the pixels takes each bin's
//      count with atomicExchange(…, 0) — the first pixel of a bin gets the count, the others 0 —
//      which visits only occupied bins and leaves the global scratch zeroed for the next chunk.
#extension GL_GOOGLE_include_directive : require

#include "kernel_types.glsl"
#include "primitive_intersect.glsl"

layout(local_size_x = 64) in;
layout(constant_id = 0) const uint GROUP_CAP = 64;        // ≥ group count
layout(constant_id = 1) const uint SHARED_HIST_WORDS = 1; // group count × 1152 when FLAG_SHARED_HIST
layout(constant_id = 2) const uint PART_CAP = 16;         // ≥ part count

layout(push_constant) uniform Params {
  uint item_count;
  uint parts;
  uint groups;
  uint flags;
  uint result_stride;   // RESULT_HEADER + 2 · groups
  uint pad0, pad1, pad2;
} params;

layout(std430, binding = 0) readonly buffer Primitives { PrimitiveParams primitives[]; };
layout(std430, binding = 1) readonly buffer Instances { PartInstance instances[]; };
layout(std430, binding = 2) readonly buffer Items { ItemGpu items[]; };
layout(std430, binding = 3) readonly buffer Views { ViewGpu views[]; };
layout(std430, binding = 4) readonly buffer Pixels { uint pixels[]; };
layout(std430, binding = 5) readonly buffer RegionTable { uint region_table[]; };   // [P] region base, then group of each dense region
layout(std430, binding = 6) readonly buffer SqrtReference { float sqrt_reference[]; };
layout(std430, binding = 7) coherent buffer Labels { uint labels[]; };
layout(std430, binding = 8) writeonly buffer Depth { float depth[]; };
layout(std430, binding = 9) coherent buffer Histograms { uint histograms[]; };
layout(std430, binding = 10) writeonly buffer Results { uint results[]; };

shared uint s_group_pixels[GROUP_CAP];
shared uint s_bc[GROUP_CAP];
shared uint s_stats[5];
shared uint s_hist[SHARED_HIST_WORDS];
// The item's part transforms and primitives: read by every pixel, so staged once per item.
shared PartInstance s_inst[PART_CAP];
shared PrimitiveParams s_prim[PART_CAP];

const uint WG = 64u;

uint group_of_label(uint label) {
  uint part = (label >> 16) - 1u;
  uint dense = region_table[part] + (label & 0xFFFFu);
  return region_table[params.parts + dense];
}

uint bc_fixed(uint count, uint n, uint bin_index) {
  precise float term = sqrt(float(count) / float(n)) * sqrt_reference[bin_index];
  return uint((term * BC_SCALE) + 0.5);
}

void main() {
  const uint item = gl_WorkGroupID.x;
  const uint lid = gl_LocalInvocationIndex;
  const ItemGpu it = items[item];
  const ViewGpu view = views[it.view];
  const int rw = it.x1 - it.x0;
  const int rh = it.y1 - it.y0;
  const uint area = uint(max(rw, 0) * max(rh, 0));
  const uint G = params.groups;
  const bool shared_hist = (params.flags & FLAG_SHARED_HIST) != 0u;
  const bool want_hist = (params.flags & FLAG_HISTOGRAMS) != 0u;
  const uint hist_base = item * G * COLOUR_BINS;

  for (uint g = lid; g < G; g += WG) {
    s_group_pixels[g] = 0u;
    s_bc[g] = 0u;
  }
  if (lid < 5u) s_stats[lid] = 0u;
  if (shared_hist)
    for (uint j = lid; j < G * COLOUR_BINS; j += WG) s_hist[j] = 0u;
  for (uint p = lid; p < params.parts; p += WG) {
    s_inst[p] = instances[it.instance_base + p];
    s_prim[p] = primitives[p];
  }
  memoryBarrierShared();
  barrier();

  // ---- 1. render ------------------------------------------------------------------------
  const int tiles_x = (rw + 7) / 8;
  const int tiles = area == 0u ? 0 : tiles_x * ((rh + 7) / 8);
  const bool ortho = view.orthographic != 0u;
  for (int tile = 0; tile < tiles; ++tile) {
    const int tx = it.x0 + (tile % tiles_x) * 8;
    const int ty = it.y0 + (tile / tiles_x) * 8;
    const int px = tx + int(lid & 7u);
    const int py = ty + int(lid >> 3u);
    const bool inside = px < it.x1 && py < it.y1;
    vec3 co, cd;
    pixel_ray(view, px, py, co, cd);
    float best_t = 3.4028235e38;
    uint best_region = 0u;
    int best_part = -1;
    for (uint p = 0u; p < params.parts; ++p) {
      // Per-tile culling: the test is uniform over the workgroup, so the branch is too.
      if (s_inst[p].x1 <= tx || s_inst[p].x0 >= tx + 8 || s_inst[p].y1 <= ty || s_inst[p].y0 >= ty + 8) continue;
      if (!inside) continue;
      const PartInstance inst = s_inst[p];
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
      if (intersect_primitive(s_prim[p], o, d, best_t, best_t, best_region)) best_part = int(p);
    }
    if (inside) {
      const uint pixel = it.label_base + uint((py - it.y0) * rw + (px - it.x0));
      labels[pixel] = best_part < 0 ? 0u : primitives[best_part].label_base + best_region;
      if ((params.flags & FLAG_DEPTH) != 0u) depth[pixel] = best_part < 0 ? 0.0 : best_t;
    }
  }
  memoryBarrierBuffer();
  barrier();

  // ---- 2. reduce ------------------------------------------------------------------------
  const bool observed = (params.flags & FLAG_OBSERVATION) != 0u;
  const bool edges = (params.flags & FLAG_EDGES) != 0u;
  uint my_model = 0u, my_outline = 0u, my_fg = 0u, my_bg = 0u, my_edge = 0u;
  for (uint i = lid; i < area; i += WG) {
    const uint label = labels[it.label_base + i];
    if (label == 0u) continue;
    const int lx = int(i) % rw;
    const int ly = int(i) / rw;
    // Outside the ROI is background (the ROI bounds every part), and so is outside the image.
    const bool outline = lx == 0 || lx == rw - 1 || ly == 0 || ly == rh - 1 ||
                         labels[it.label_base + i - 1u] == 0u || labels[it.label_base + i + 1u] == 0u ||
                         labels[it.label_base + i - uint(rw)] == 0u || labels[it.label_base + i + uint(rw)] == 0u;
    my_model += 1u;
    uint bin = 0u;
    if (observed) {
      const uint packed = pixels[view.pixel_offset + uint((it.y0 + ly) * view.width + it.x0 + lx)];
      bin = packed & BIN_MASK;
      const uint fg = (packed >> 11u) & 0xFFu;
      my_fg += fg;
      my_bg += 255u - fg;
      if (outline && edges) my_edge += packed >> 19u;
    }
    if (outline) my_outline += 1u;
    const uint g = group_of_label(label);
    if (g != NO_GROUP) {
      atomicAdd(s_group_pixels[g], 1u);
      if (want_hist) {
        if (shared_hist)
          atomicAdd(s_hist[g * COLOUR_BINS + bin], 1u);
        else
          atomicAdd(histograms[hist_base + g * COLOUR_BINS + bin], 1u);
      }
    }
  }
  if (my_model != 0u) {
    atomicAdd(s_stats[0], my_model);
    atomicAdd(s_stats[1], my_outline);
    atomicAdd(s_stats[2], my_fg);
    atomicAdd(s_stats[3], my_bg);
    atomicAdd(s_stats[4], my_edge);
  }
  memoryBarrierShared();
  memoryBarrierBuffer();
  barrier();

  // ---- 3. Bhattacharyya -----------------------------------------------------------------
  if ((params.flags & FLAG_REFERENCE) != 0u) {
    if (shared_hist || (params.flags & FLAG_KEEP_HIST) != 0u) {
      for (uint j = lid; j < G * COLOUR_BINS; j += WG) {
        const uint c = shared_hist ? s_hist[j] : histograms[hist_base + j];
        if (c != 0u) atomicAdd(s_bc[j / COLOUR_BINS], bc_fixed(c, s_group_pixels[j / COLOUR_BINS], j));
      }
    } else {
      for (uint i = lid; i < area; i += WG) {
        const uint label = labels[it.label_base + i];
        if (label == 0u) continue;
        const uint g = group_of_label(label);
        if (g == NO_GROUP) continue;
        const int lx = int(i) % rw;
        const int ly = int(i) / rw;
        const uint bin = pixels[view.pixel_offset + uint((it.y0 + ly) * view.width + it.x0 + lx)] & BIN_MASK;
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
  if (lid < 5u) results[rbase + lid] = s_stats[lid];
  for (uint g = lid; g < G; g += WG) {
    results[rbase + RESULT_HEADER + g] = s_group_pixels[g];
    results[rbase + RESULT_HEADER + G + g] = s_bc[g];
  }
}
