#pragma once
// Reductions of a rendered label image against a view's observation, shared by the CPU
// backends (embree, naive), so that both compute silhouettes, group counts, histograms and
// Bhattacharyya coefficients by exactly the same code (docs/rendering.md).
#include <cstdint>
#include <vector>

#include "hypotrack/render/batch_setup.hpp"
#include "hypotrack/render/renderer.hpp"

namespace hypotrack::render_detail {

// Per-request tables, built once per render() call (storage reused).
class ReductionPlan {
public:
  void setup(const BatchRequest& request, const PreparedBatch& prepared);

  const BatchRequest* request = nullptr;
  const PreparedBatch* prepared = nullptr;
  std::vector<std::uint32_t> group_of_label_base;  // [label >> 16 = p + 1]: index of (part p, region 0) in group_of
  const std::uint16_t* group_of = nullptr;         // dense region → group
  int groups = 0;
  bool accumulate_histograms = false;              // histograms asked for, or needed for the BC
  std::vector<float> sqrt_reference;               // [g·kColourBins + b] = √ref as the kernel has it, empty without reference

private:
  RegionGroups default_groups_;
};

// Per-thread working memory: one (hypothesis, view)'s histograms and which bins they touched.
struct ReductionScratch {
  std::vector<std::uint32_t> histograms;  // [g·kColourBins + b], all zero between items
  std::vector<std::uint64_t> touched;     // [g·kWords + w] bit set per non-zero bin
  std::vector<std::uint64_t> masks;       // model-pixel bits per row, with a background row either side
  void reserve(int groups);
};

// Sizes every per-item array of `result` for the request (never shrinking storage) and fills the
// identification fields, image offsets and ROIs.
void prepare_result(const ReductionPlan& plan, std::string_view backend, std::string device, BatchResult& result);

// Reduces the label image of item (h, v): `labels` and `depth` cover `area` (row-major, stride
// area.width()), everything outside `area` is background. Writes the item's silhouette, group
// pixels, BC and (if asked) histograms, labels and depth into `result`.
void reduce_item(const ReductionPlan& plan, int h, int v, const Roi& area, const std::uint32_t* labels,
                 const float* depth, ReductionScratch& scratch, BatchResult& result);

}  // namespace hypotrack::render_detail
