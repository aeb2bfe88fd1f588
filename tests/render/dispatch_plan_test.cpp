// The Vulkan renderer's dispatch planning (src/render/vulkan/dispatch_plan.hpp), without a
// driver: which limit bounds a chunk, limits hit exactly, an item too large, no items.
#include <gtest/gtest.h>

#include <cstdint>
#include <vector>

#include "hypotrack/render/batch_setup.hpp"
#include "render/vulkan/dispatch_plan.hpp"

namespace hypotrack::vk {
namespace {

constexpr std::uint64_t kMiB = std::uint64_t{1} << 20;

// Limits that bound nothing in the cases below unless a case lowers one.
DispatchLimits roomy() { return {std::uint64_t{1} << 32, std::uint32_t{1} << 30, 65535}; }

// 15 parts, the standard body's; 8 + 2·15 result words.
DispatchSizes body_sizes() { return {15, 38, 0, 0, 0}; }

// Items whose ROIs have these areas (w × 1 rectangles).
std::vector<Roi> rois_of(const std::vector<int>& areas) {
  std::vector<Roi> rois;
  for (int a : areas) rois.push_back({0, 0, a, a > 0 ? 1 : 0});
  return rois;
}

TEST(DispatchPlan, NoItemsNoChunks) {
  const DispatchPlan plan = plan_dispatches(roomy(), body_sizes(), {});
  EXPECT_TRUE(plan.chunks.empty());
  EXPECT_FALSE(plan.too_large);
  EXPECT_GE(plan.max_items, 1u);
}

TEST(DispatchPlan, ScratchBudgetBoundsThePixels) {
  const DispatchPlan plan = plan_dispatches(roomy(), body_sizes(), rois_of({1}));
  EXPECT_EQ(plan.max_pixels, kScratchBudget / kSurfaceBytesPerPixel);   // 16 Mi pixels of 8 bytes
  EXPECT_EQ(plan.max_items, 65535u);                                   // one workgroup per item
  ASSERT_EQ(plan.chunks.size(), 1u);
  EXPECT_EQ(plan.chunks[0], (DispatchChunk{0, 1, 1}));
}

TEST(DispatchPlan, EachLimitBoundsTheItems) {
  constexpr std::uint64_t part_bytes = sizeof(PartInstance);
  static_assert(sizeof(Footprint) == sizeof(PartInstance));
  // A storage buffer range of 10 items' part instances (and the scratch below it: 9600 bytes).
  DispatchLimits range = roomy();
  range.max_storage_buffer_range = 10 * 15 * part_bytes;
  DispatchPlan plan = plan_dispatches(range, body_sizes(), {});
  EXPECT_EQ(plan.max_items, 10u);
  EXPECT_EQ(plan.max_pixels, 10 * 15 * part_bytes / kSurfaceBytesPerPixel);

  // Texels: 4 per part instance, 7 items' worth; the pixel scratch is a texel buffer too.
  DispatchLimits texels = roomy();
  texels.max_texel_buffer_elements = 7 * 15 * 4;
  plan = plan_dispatches(texels, body_sizes(), {});
  EXPECT_EQ(plan.max_items, 7u);
  EXPECT_EQ(plan.max_pixels, 7u * 15 * 4);

  // The results' binding: 38 words per item within 10 MiB of range, below the parts' bound.
  DispatchLimits results = roomy();
  results.max_storage_buffer_range = 10 * kMiB;
  DispatchSizes wide = body_sizes();
  wide.result_words = 100000;
  EXPECT_EQ(plan_dispatches(results, wide, {}).max_items, 10 * kMiB / (4 * 100000));

  // The global histogram scratch: 15 groups × 1152 bins per item in 128 MiB.
  DispatchSizes hist = body_sizes();
  hist.histogram_words = 15 * kColourBins;
  EXPECT_EQ(plan_dispatches(roomy(), hist, {}).max_items, kScratchBudget / (4 * 15 * kColourBins));

  // The options' caps.
  DispatchSizes capped = body_sizes();
  capped.max_chunk_items = 5;
  capped.max_chunk_pixels = 1000;
  plan = plan_dispatches(roomy(), capped, {});
  EXPECT_EQ(plan.max_items, 5u);
  EXPECT_EQ(plan.max_pixels, 1000u);

  // Limits too small for a single item still allow chunks of one (the allocation then decides).
  DispatchLimits tiny = roomy();
  tiny.max_texel_buffer_elements = 3;
  EXPECT_EQ(plan_dispatches(tiny, body_sizes(), {}).max_items, 1u);
}

TEST(DispatchPlan, ItemLimitHitExactly) {
  DispatchSizes sizes = body_sizes();
  sizes.max_chunk_items = 3;
  DispatchPlan plan = plan_dispatches(roomy(), sizes, rois_of({1, 2, 3, 4, 5, 6}));
  EXPECT_EQ(plan.chunks, (std::vector<DispatchChunk>{{0, 3, 6}, {3, 6, 15}}));
  plan = plan_dispatches(roomy(), sizes, rois_of({1, 2, 3, 4, 5, 6, 7}));
  EXPECT_EQ(plan.chunks, (std::vector<DispatchChunk>{{0, 3, 6}, {3, 6, 15}, {6, 7, 7}}));
  EXPECT_FALSE(plan.too_large);
}

TEST(DispatchPlan, PixelLimitHitExactly) {
  DispatchSizes sizes = body_sizes();
  sizes.max_chunk_pixels = 100;
  // 40 + 60 fill a chunk exactly; one pixel more starts the next.
  DispatchPlan plan = plan_dispatches(roomy(), sizes, rois_of({40, 60, 1}));
  EXPECT_EQ(plan.chunks, (std::vector<DispatchChunk>{{0, 2, 100}, {2, 3, 1}}));
  plan = plan_dispatches(roomy(), sizes, rois_of({40, 61}));
  EXPECT_EQ(plan.chunks, (std::vector<DispatchChunk>{{0, 1, 40}, {1, 2, 61}}));
  // One item of exactly the limit is its own chunk.
  plan = plan_dispatches(roomy(), sizes, rois_of({100, 100}));
  EXPECT_EQ(plan.chunks, (std::vector<DispatchChunk>{{0, 1, 100}, {1, 2, 100}}));
  EXPECT_FALSE(plan.too_large);
}

TEST(DispatchPlan, EmptyRoisCostNoPixels) {
  DispatchSizes sizes = body_sizes();
  sizes.max_chunk_items = 4;
  sizes.max_chunk_pixels = 10;
  const DispatchPlan plan = plan_dispatches(roomy(), sizes, rois_of({10, 0, 0, 0, 0, 10}));
  EXPECT_EQ(plan.chunks, (std::vector<DispatchChunk>{{0, 4, 10}, {4, 6, 10}}));
}

TEST(DispatchPlan, ItemTooLargeEndsThePlanBeforeIt) {
  DispatchSizes sizes = body_sizes();
  sizes.max_chunk_pixels = 100;
  DispatchPlan plan = plan_dispatches(roomy(), sizes, rois_of({50, 30, 101, 10}));
  EXPECT_EQ(plan.chunks, (std::vector<DispatchChunk>{{0, 2, 80}}));
  ASSERT_TRUE(plan.too_large);
  EXPECT_EQ(*plan.too_large, 2u);

  plan = plan_dispatches(roomy(), sizes, rois_of({101}));
  EXPECT_TRUE(plan.chunks.empty());
  ASSERT_TRUE(plan.too_large);
  EXPECT_EQ(*plan.too_large, 0u);
}

}  // namespace
}  // namespace hypotrack::vk
