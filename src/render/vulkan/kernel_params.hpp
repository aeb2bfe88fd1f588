#pragma once
// C++ mirrors of the std430 structures and push constants in shaders/kernel_types.glsl and
// shaders/render.comp. Scalar members only, so std430 offsets equal the C++ ones; the
// static_asserts keep both sides in step.
#include <cstddef>
#include <cstdint>

#include "hypotrack/render/batch_setup.hpp"

namespace hypotrack::vk {

// batch_setup's ViewParams with its padding word carrying the view's observation offset.
struct ViewGpu {
  float scale_x, offset_x, scale_y, offset_y;
  std::uint32_t orthographic;
  std::int32_t width, height;
  std::uint32_t pixel_offset;
};
static_assert(sizeof(ViewGpu) == 32 && sizeof(ViewGpu) == sizeof(ViewParams));
static_assert(offsetof(ViewGpu, scale_x) == offsetof(ViewParams, scale_x) &&
              offsetof(ViewGpu, offset_y) == offsetof(ViewParams, offset_y) &&
              offsetof(ViewGpu, orthographic) == offsetof(ViewParams, orthographic) &&
              offsetof(ViewGpu, width) == offsetof(ViewParams, width) &&
              offsetof(ViewGpu, height) == offsetof(ViewParams, height) && offsetof(ViewGpu, pixel_offset) == 28);

struct ItemGpu {
  std::int32_t x0, y0, x1, y1;
  std::uint32_t view;
  std::uint32_t instance_base;
  std::uint32_t label_base;
  std::uint32_t pad;
};
static_assert(sizeof(ItemGpu) == 32);
static_assert(offsetof(ItemGpu, x0) == 0 && offsetof(ItemGpu, y1) == 12 && offsetof(ItemGpu, view) == 16 &&
              offsetof(ItemGpu, instance_base) == 20 && offsetof(ItemGpu, label_base) == 24);

// The push constants of render.comp.
struct RenderKernelParams {
  std::uint32_t item_count;
  std::uint32_t parts;
  std::uint32_t groups;
  std::uint32_t flags;
  std::uint32_t result_stride;
  std::uint32_t pad[3];
};
static_assert(sizeof(RenderKernelParams) == 32);
static_assert(offsetof(RenderKernelParams, item_count) == 0 && offsetof(RenderKernelParams, parts) == 4 &&
              offsetof(RenderKernelParams, groups) == 8 && offsetof(RenderKernelParams, flags) == 12 &&
              offsetof(RenderKernelParams, result_stride) == 16);

// Flags and constants of shaders/kernel_types.glsl.
enum KernelFlags : std::uint32_t {
  kFlagObservation = 1u,
  kFlagEdges = 2u,
  kFlagReference = 4u,
  kFlagHistograms = 8u,
  kFlagKeepHistograms = 16u,
  kFlagDepth = 32u,
  kFlagSharedHistograms = 64u,
  kFlagRowSpans = 128u,
};
constexpr std::uint32_t kResultHeader = 8;        // model, outline, fg, bg, edge, high words of fg, bg, edge
constexpr std::uint32_t kDepthKey = 0x7F7FFFFFu;   // the scratch keeps depth bits XOR this: zero reads as FLT_MAX
constexpr std::uint32_t kWorkgroupSize = 64;     // the smallest on a GPU (CPU devices: one subgroup); render.comp's local_size_x_id
constexpr std::uint32_t kMinWorkgroup = 8;       // render.comp clears and writes its 8 silhouette words one per invocation
constexpr int kMaxParts = 32;                     // the kernel keeps parts in 32-bit masks
constexpr int kBinBits = 11;                      // packed pixel: bin | fg << 11 | edge << 19
static_assert(kColourBins <= (1 << kBinBits));

}  // namespace hypotrack::vk
