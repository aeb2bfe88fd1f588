// std430 structures shared by the kernels, mirrored in C++ by src/render/vulkan/kernel_params.hpp
// (PrimitiveParams and PartInstance by include/hypotrack/render/batch_setup.hpp); the C++ side
// static_asserts every size and offset.
#ifndef HYPOTRACK_KERNEL_TYPES_GLSL
#define HYPOTRACK_KERNEL_TYPES_GLSL

struct PrimitiveParams {
  uint kind;
  uint l_divisions;
  uint theta_divisions;
  uint label_base;
  float radius0[2];
  float taper;
  float len;
};

struct PartInstance {
  float m[12];       // camera → part, row-major 3×4
  int x0, y0, x1, y1;
};

// batch_setup.hpp's ViewParams, its padding word used for the view's observation offset.
struct ViewGpu {
  float scale_x, offset_x, scale_y, offset_y;
  uint orthographic;
  int width, height;
  uint pixel_offset;   // first pixel of this view in the packed observation buffer
};

// One (hypothesis, view) of the current chunk.
struct ItemGpu {
  int x0, y0, x1, y1;   // region of interest
  uint view;
  uint instance_base;   // first PartInstance of this item in the chunk's instance buffer
  uint label_base;      // first ROI pixel of this item in the label/depth scratch
  uint pad;
};

// Loaders from RGBA32UI texel buffers, texel by texel in the std430 member order above.
PrimitiveParams load_primitive(usamplerBuffer texels, uint p) {
  const uvec4 a = texelFetch(texels, int(2u * p));
  const uvec4 b = texelFetch(texels, int(2u * p + 1u));
  PrimitiveParams r;
  r.kind = a.x;
  r.l_divisions = a.y;
  r.theta_divisions = a.z;
  r.label_base = a.w;
  r.radius0[0] = uintBitsToFloat(b.x);
  r.radius0[1] = uintBitsToFloat(b.y);
  r.taper = uintBitsToFloat(b.z);
  r.len = uintBitsToFloat(b.w);
  return r;
}

PartInstance load_instance(usamplerBuffer texels, uint i) {
  PartInstance r;
  for (int t = 0; t < 3; ++t) {
    const uvec4 m = texelFetch(texels, int(4u * i) + t);
    r.m[4 * t] = uintBitsToFloat(m.x);
    r.m[4 * t + 1] = uintBitsToFloat(m.y);
    r.m[4 * t + 2] = uintBitsToFloat(m.z);
    r.m[4 * t + 3] = uintBitsToFloat(m.w);
  }
  const ivec4 bounds = ivec4(texelFetch(texels, int(4u * i) + 3));
  r.x0 = bounds.x;
  r.y0 = bounds.y;
  r.x1 = bounds.z;
  r.y1 = bounds.w;
  return r;
}

ViewGpu load_view(usamplerBuffer texels, uint v) {
  const uvec4 a = texelFetch(texels, int(2u * v));
  const uvec4 b = texelFetch(texels, int(2u * v + 1u));
  return ViewGpu(uintBitsToFloat(a.x), uintBitsToFloat(a.y), uintBitsToFloat(a.z), uintBitsToFloat(a.w), b.x,
                 int(b.y), int(b.z), b.w);
}

ItemGpu load_item(usamplerBuffer texels, uint i) {
  const ivec4 a = ivec4(texelFetch(texels, int(2u * i)));
  const uvec4 b = texelFetch(texels, int(2u * i + 1u));
  return ItemGpu(a.x, a.y, a.z, a.w, b.x, b.y, b.z, b.w);
}

// batch_setup.hpp's Footprint: the convex hull of a part's projected bounding box (cones: frustum), 8 vertices.
vec2[8] load_footprint(usamplerBuffer texels, uint i) {
  vec2 v[8];
  for (int t = 0; t < 4; ++t) {
    const vec4 q = uintBitsToFloat(texelFetch(texels, int(4u * i) + t));
    v[2 * t] = q.xy;
    v[2 * t + 1] = q.zw;
  }
  return v;
}

// batch_setup.cpp's footprint_span: pixels [x, y) of image row v the footprint may cover.
ivec2 footprint_span(vec2 v[8], int row) {
  const float y = float(row) + 0.5;
  float lo = 3.0e38, hi = -3.0e38;
  for (int k = 0; k < 8; ++k) {
    const vec2 a = v[k], b = v[(k + 1) & 7];
    if (min(a.y, b.y) <= y && y <= max(a.y, b.y)) {
      const float x = a.y == b.y ? a.x : a.x + (y - a.y) / (b.y - a.y) * (b.x - a.x);
      const float x_other = a.y == b.y ? b.x : x;
      lo = min(lo, min(x, x_other));
      hi = max(hi, max(x, x_other));
    }
  }
  const float far_px = 16777216.0, margin = 0.05;   // kSpanMargin
  return lo <= hi ? ivec2(int(ceil(clamp(lo - 0.5 - margin, -far_px, far_px))),
                          int(floor(clamp(hi - 0.5 + margin, -far_px, far_px))) + 1)
                  : ivec2(0);
}

// Push constants of render.comp (RenderKernelParams in C++).
const uint FLAG_OBSERVATION = 1u;   // pixels[] holds bins / foreground / edges
const uint FLAG_EDGES = 2u;         // edge distances are valid
const uint FLAG_REFERENCE = 4u;     // compute Bhattacharyya against sqrt_reference[]
const uint FLAG_HISTOGRAMS = 8u;    // accumulate histograms (for output or Bhattacharyya)
const uint FLAG_KEEP_HIST = 16u;    // histograms are returned: dense scan, no clearing
const uint FLAG_DEPTH = 32u;        // depth is returned (the scratch is always written)
const uint FLAG_SHARED_HIST = 64u;  // histograms fit in shared memory
const uint FLAG_ROW_SPANS = 128u;   // the reduction walks each row's footprint union (ROW_CAP ≥ ROI height)

// Packed observation pixel: bin (11 bits) | foreground << 11 (8 bits) | edge << 19 (8 bits).
const uint BIN_MASK = 0x7FFu;
const uint NO_GROUP = 0xFFFFu;
const uint COLOUR_BINS = 1152u;
const uint RESULT_HEADER = 8u;      // model, outline, fg, bg, edge, high words of fg, bg, edge; then G counts, G BCs
const float BC_SCALE = 2147483648.0;   // Bhattacharyya terms summed in 2^-31 fixed point
// The scratch keeps depth bits XOR this, so that a zero-filled scratch reads as FLT_MAX.
const uint DEPTH_KEY = 0x7F7FFFFFu;

#endif
