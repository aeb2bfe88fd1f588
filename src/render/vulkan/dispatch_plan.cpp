#include "render/vulkan/dispatch_plan.hpp"

#include <algorithm>

#include "hypotrack/render/batch_setup.hpp"

namespace hypotrack::vk {

DispatchPlan plan_dispatches(const DispatchLimits& limits, const DispatchSizes& sizes, std::span<const Roi> rois) {
  constexpr std::size_t kTexelBytes = 16;   // an RGBA32UI texel: instances and footprints
  constexpr std::size_t kPartBytes = std::max(sizeof(PartInstance), sizeof(Footprint));
  const std::uint64_t range = limits.max_storage_buffer_range;
  const std::uint64_t scratch = std::min(range, kScratchBudget);
  const auto parts = static_cast<std::uint64_t>(std::max(sizes.parts, 1));

  DispatchPlan plan;
  std::uint64_t max_pixels = std::min<std::uint64_t>(scratch / kSurfaceBytesPerPixel, limits.max_texel_buffer_elements);
  if (sizes.max_chunk_pixels) max_pixels = std::min<std::uint64_t>(max_pixels, sizes.max_chunk_pixels);
  std::uint64_t max_items = limits.max_workgroup_count;
  max_items = std::min(max_items, range / (kPartBytes * parts));
  max_items = std::min(max_items, limits.max_texel_buffer_elements / (kPartBytes / kTexelBytes * parts));
  max_items = std::min(max_items, range / (sizeof(std::uint32_t) * std::max<std::uint64_t>(sizes.result_words, 1)));
  if (sizes.histogram_words) max_items = std::min(max_items, scratch / (sizeof(std::uint32_t) * sizes.histogram_words));
  if (sizes.max_chunk_items) max_items = std::min<std::uint64_t>(max_items, sizes.max_chunk_items);
  plan.max_items = static_cast<std::size_t>(std::max<std::uint64_t>(max_items, 1));
  plan.max_pixels = static_cast<std::size_t>(max_pixels);

  for (std::size_t begin = 0; begin < rois.size();) {
    DispatchChunk chunk{begin, begin, 0};
    while (chunk.end < rois.size() && chunk.end - begin < plan.max_items &&
           chunk.pixels + rois[chunk.end].area() <= plan.max_pixels)
      chunk.pixels += rois[chunk.end++].area();
    if (chunk.end == begin) {
      plan.too_large = begin;
      break;
    }
    plan.chunks.push_back(chunk);
    begin = chunk.end;
  }
  return plan;
}

}  // namespace hypotrack::vk
