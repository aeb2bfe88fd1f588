#include "render/cpu_reduction.hpp"

#include <emmintrin.h>

#include <algorithm>
#include <bit>
#include <cmath>

#include "render/bhattacharyya_fixed.hpp"

namespace hypotrack::render_detail {
namespace {

constexpr int kWords = (kColourBins + 63) / 64;  // touched-bin bit words per group

}  // namespace

void ReductionPlan::setup(const BatchRequest& req, const PreparedBatch& prep) {
  request = &req;
  prepared = &prep;
  const BodyModel& body = *req.body;
  const RegionGroups* table = req.groups;
  if (table == nullptr) {
    default_groups_ = groups_per_part(body);
    table = &default_groups_;
  }
  group_of = table->group_of.data();
  groups = table->group_count;
  group_of_label_base.assign(body.parts.size() + 1, 0u);
  for (std::size_t p = 0; p < body.parts.size(); ++p)
    group_of_label_base[p + 1] = static_cast<std::uint32_t>(body.region_base(static_cast<int>(p)));
  const bool observed = !req.observations.empty();
  accumulate_histograms = observed && (req.outputs.histograms || !req.reference.empty());
  sqrt_reference.resize(observed ? req.reference.size() : 0);
  for (std::size_t i = 0; i < sqrt_reference.size(); ++i) sqrt_reference[i] = std::sqrt(req.reference[i]);
}

void ReductionScratch::reserve(int groups) {
  const std::size_t bins = static_cast<std::size_t>(groups) * kColourBins;
  if (histograms.size() < bins) histograms.resize(bins, 0);
  const std::size_t words = static_cast<std::size_t>(groups) * kWords;
  if (touched.size() < words) touched.resize(words, 0);
}

void prepare_result(const ReductionPlan& plan, std::string_view backend, std::string device, BatchResult& result) {
  const BatchRequest& req = *plan.request;
  const int V = static_cast<int>(req.views.size());
  const std::size_t items = static_cast<std::size_t>(req.hypotheses) * V;
  const std::size_t G = static_cast<std::size_t>(plan.groups);
  result.backend = backend;
  result.device = std::move(device);
  result.hypotheses = req.hypotheses;
  result.views = V;
  result.groups = plan.groups;
  result.rois.assign(plan.prepared->rois.begin(), plan.prepared->rois.end());
  result.silhouettes.resize(items);
  result.group_pixels.resize(items * G);
  result.bhattacharyya.resize(items * G);
  result.histograms.resize(req.outputs.histograms ? items * G * kColourBins : 0);
  result.image_offsets.resize(items);
  std::size_t offset = 0;
  for (std::size_t i = 0; i < items; ++i) {
    result.image_offsets[i] = offset;
    const Camera& cam = req.views[i % V];
    offset += static_cast<std::size_t>(cam.width) * static_cast<std::size_t>(cam.height);
  }
  result.labels.resize(req.outputs.labels ? offset : 0);
  result.depth.resize(req.outputs.depth ? offset : 0);
  result.stages = StageTimes{};
  result.layered_items = 0;
}

void reduce_item(const ReductionPlan& plan, int h, int v, const Roi& area, const std::uint32_t* labels,
                 const float* depth, ReductionScratch& scratch, BatchResult& result) {
  const BatchRequest& req = *plan.request;
  const std::size_t item = result.index(h, v);
  const int G = plan.groups;
  const int width = req.views[v].width;
  const ViewObservation* obs = req.observations.empty() ? nullptr : &req.observations[v];
  const bool edges = obs != nullptr && !obs->edge_distance.empty();
  const bool histogram = plan.accumulate_histograms;
  std::uint32_t* group_pixels = result.group_pixels.data() + item * G;
  std::fill_n(group_pixels, G, 0u);
  std::uint32_t* hist = scratch.histograms.data();
  std::uint64_t* touched = scratch.touched.data();

  // Per row, bit x of a 64-bit word is set when pixel x is a model pixel; a pixel is on the
  // outline unless its four neighbours' bits are all set (outside the area is background). The
  // pixel loops then visit only model pixels, without a branch on the label per pixel.
  const int aw = area.width(), ah = area.height();
  const int row_words = (aw + 63) / 64;
  const std::size_t mask_words = static_cast<std::size_t>(ah + 2) * row_words;
  if (scratch.masks.size() < mask_words) scratch.masks.resize(mask_words);
  std::uint64_t* masks = scratch.masks.data() + row_words;   // row −1 and row ah are all background
  std::fill_n(masks - row_words, row_words, 0u);
  std::fill_n(masks + static_cast<std::size_t>(ah) * row_words, row_words, 0u);
  for (int y = 0; y < ah; ++y) {
    const std::uint32_t* row = labels + static_cast<std::size_t>(y) * aw;
    std::uint64_t* m = masks + static_cast<std::size_t>(y) * row_words;
    for (int w = 0; w < row_words; ++w) {
      const int x0 = w * 64, n = std::min(64, aw - x0);
      std::uint64_t bits = 0;
      int i = 0;
      for (; i + 4 <= n; i += 4) {   // four labels per SSE2 compare
        const __m128i labels4 = _mm_loadu_si128(reinterpret_cast<const __m128i*>(row + x0 + i));
        const int background = _mm_movemask_ps(_mm_castsi128_ps(_mm_cmpeq_epi32(labels4, _mm_setzero_si128())));
        bits |= static_cast<std::uint64_t>(~background & 0xF) << i;
      }
      for (; i < n; ++i) bits |= static_cast<std::uint64_t>(row[x0 + i] != kBackgroundLabel) << i;
      m[w] = bits;
    }
  }

  SilhouetteStats s{};
  const std::uint32_t* group_base = plan.group_of_label_base.data();
  const std::uint16_t* group_of = plan.group_of;
  const std::uint8_t* foreground = obs != nullptr ? obs->foreground.data() : nullptr;
  const std::uint8_t* edge_distance = edges ? obs->edge_distance.data() : nullptr;
  const std::uint16_t* bins = histogram ? obs->bins.data() : nullptr;
  std::uint64_t fg_sum = 0, edge_sum = 0;
  std::uint32_t model_pixels = 0, outline_pixels = 0;
  for (int y = 0; y < ah; ++y) {
    const std::uint32_t* row = labels + static_cast<std::size_t>(y) * aw;
    const std::uint64_t* m = masks + static_cast<std::size_t>(y) * row_words;
    const std::size_t pixel0 = static_cast<std::size_t>(area.y0 + y) * width + area.x0;
    for (int w = 0; w < row_words; ++w) {
      const std::uint64_t bits = m[w];
      if (bits == 0) continue;
      const std::uint64_t left = (bits << 1) | (w > 0 ? m[w - 1] >> 63 : 0u);
      const std::uint64_t right = (bits >> 1) | (w + 1 < row_words ? m[w + 1] << 63 : 0u);
      const std::uint64_t inner = left & right & m[w - row_words] & m[w + row_words];
      const std::uint64_t outline = bits & ~inner;
      // Counted in the loops (std::popcount is a library call on the x86-64 baseline).
      const int x0 = w * 64;
      for (std::uint64_t b = outline; b != 0; b &= b - 1) {
        ++outline_pixels;
        if (edge_distance != nullptr) edge_sum += edge_distance[pixel0 + x0 + std::countr_zero(b)];
      }
      for (std::uint64_t b = bits; b != 0; b &= b - 1) {
        ++model_pixels;
        const int x = x0 + std::countr_zero(b);
        const std::size_t pixel = pixel0 + x;
        if (foreground != nullptr) fg_sum += foreground[pixel];   // bg_sum = Σ (255 − fg) follows
        const std::uint32_t label = row[x];
        const std::uint16_t g = group_of[group_base[label >> 16] + label_region(label)];
        if (g == kNoGroup) continue;
        ++group_pixels[g];   // before the BC pass: its fixed-point terms need n
        if (bins != nullptr) {
          // The touched bit is set unconditionally: a branch on the bin's first count mispredicts.
          const unsigned bin = bins[pixel];
          ++hist[static_cast<std::size_t>(g) * kColourBins + bin];
          touched[static_cast<std::size_t>(g) * kWords + bin / 64] |= std::uint64_t{1} << (bin % 64);
        }
      }
    }
  }
  s.model_pixels = model_pixels;
  s.outline_pixels = outline_pixels;
  if (obs != nullptr) {
    s.fg_sum = fg_sum;
    s.edge_sum = edge_sum;
    s.bg_sum = std::uint64_t{255} * s.model_pixels - s.fg_sum;
  }
  result.silhouettes[item] = s;

  // BC_g in the kernel's fixed point (render/bhattacharyya_fixed.hpp): bit-identical to Vulkan.
  // The touched-bin words enumerate exactly the non-zero bins.
  float* bc = result.bhattacharyya.data() + item * G;
  std::uint32_t* out_hist = req.outputs.histograms ? result.histograms.data() + item * G * kColourBins : nullptr;
  if (out_hist != nullptr) std::fill_n(out_hist, static_cast<std::size_t>(G) * kColourBins, 0u);
  const bool with_reference = !plan.sqrt_reference.empty();
  for (int g = 0; g < G; ++g) {
    const std::uint32_t n = group_pixels[g];
    std::uint32_t sum = 0;
    if (histogram) {
      std::uint32_t* gh = hist + static_cast<std::size_t>(g) * kColourBins;
      const float* ref = with_reference ? plan.sqrt_reference.data() + static_cast<std::size_t>(g) * kColourBins : nullptr;
      std::uint64_t* words = touched + static_cast<std::size_t>(g) * kWords;
      for (int w = 0; w < kWords; ++w) {
        for (std::uint64_t bits = words[w]; bits != 0; bits &= bits - 1) {
          const int bin = w * 64 + __builtin_ctzll(bits);
          const std::uint32_t count = gh[bin];
          if (ref != nullptr) sum += bhattacharyya_term_fixed(count, n, ref[bin]);
          if (out_hist != nullptr) out_hist[static_cast<std::size_t>(g) * kColourBins + bin] = count;
          gh[bin] = 0;
        }
        words[w] = 0;
      }
    }
    bc[g] = (with_reference && n > 0) ? bhattacharyya_from_fixed(sum) : 0.0f;
  }

  if (!result.labels.empty() || !result.depth.empty()) {
    const Camera& cam = req.views[v];
    const std::size_t frame = static_cast<std::size_t>(cam.width) * cam.height;
    const std::size_t offset = result.image_offsets[item];
    if (!result.labels.empty()) {
      std::uint32_t* dst = result.labels.data() + offset;
      std::fill_n(dst, frame, kBackgroundLabel);
      for (int y = 0; y < ah; ++y)
        std::copy_n(labels + static_cast<std::size_t>(y) * aw, aw,
                    dst + static_cast<std::size_t>(area.y0 + y) * cam.width + area.x0);
    }
    if (!result.depth.empty()) {
      float* dst = result.depth.data() + offset;
      std::fill_n(dst, frame, 0.0f);
      for (int y = 0; y < ah; ++y)
        std::copy_n(depth + static_cast<std::size_t>(y) * aw, aw,
                    dst + static_cast<std::size_t>(area.y0 + y) * cam.width + area.x0);
    }
  }
}

}  // namespace hypotrack::render_detail
