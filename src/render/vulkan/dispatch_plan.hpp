#pragma once
// How the Vulkan renderer splits a batch into dispatches (docs/vulkan.md, "Chunking and
// memory"): a pure function of the device's limits, the per-item sizes and the items' regions
// of interest, so that it is tested without a driver (tests/render/dispatch_plan_test.cpp).
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "hypotrack/render/renderer.hpp"

namespace hypotrack::vk {

// Each scratch buffer (the (label, depth) pairs, the histograms) stays within this many bytes,
// whatever the device allows, so that the largest batch stays far below 2 GiB: allocation
// failure is never relied on (lavapipe "succeeds" at allocating 3 GiB).
constexpr std::uint64_t kScratchBudget = std::uint64_t{128} << 20;
// The (label, depth) scratch holds a (label, depth bits) pair per ROI pixel.
constexpr std::uint64_t kSurfaceBytesPerPixel = 2 * sizeof(std::uint32_t);

// The VkPhysicalDeviceLimits a plan depends on.
struct DispatchLimits {
  std::uint64_t max_storage_buffer_range = 0;
  std::uint32_t max_texel_buffer_elements = 0;
  std::uint32_t max_workgroup_count = 0;   // maxComputeWorkGroupCount[0]: one workgroup per item
};

// What each item of the batch needs, and the caps VulkanOptions sets (0: none).
struct DispatchSizes {
  int parts = 0;                      // PartInstance and Footprint entries per item
  std::uint32_t result_words = 0;     // result words per item
  std::size_t histogram_words = 0;    // global histogram scratch words per item; 0: none
  std::size_t max_chunk_items = 0;
  std::size_t max_chunk_pixels = 0;
};

struct DispatchChunk {
  std::size_t begin = 0, end = 0;   // items [begin, end), one dispatch
  std::size_t pixels = 0;           // their ROI pixels: the (label, depth) scratch they use
  bool operator==(const DispatchChunk&) const = default;
};

struct DispatchPlan {
  std::size_t max_items = 0;    // per chunk, at least 1
  std::size_t max_pixels = 0;   // of the (label, depth) scratch per chunk
  std::vector<DispatchChunk> chunks;   // consecutive, from item 0
  // The first item whose ROI alone exceeds max_pixels: the chunks end before it.
  std::optional<std::size_t> too_large;
};

// Greedy: each chunk takes items in order while it has fewer than max_items and their ROI
// pixels stay within max_pixels. Every binding stays within maxStorageBufferRange (texel
// bindings within maxTexelBufferElements), a dispatch within maxComputeWorkGroupCount and each
// scratch within kScratchBudget.
DispatchPlan plan_dispatches(const DispatchLimits& limits, const DispatchSizes& sizes, std::span<const Roi> rois);

}  // namespace hypotrack::vk
