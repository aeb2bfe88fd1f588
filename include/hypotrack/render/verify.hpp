#pragma once
// Verification of one renderer against another (the Vulkan backend against the Embree
// reference): the same random batch of real poses on both, compared pixel by pixel, plus the
// reductions. Shared by `hypotrack verify` and the tests.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "hypotrack/io/bvh.hpp"
#include "hypotrack/render/renderer.hpp"

namespace hypotrack {

// Agreement of a test result with a reference result of the same request. The full path
// (labels, depth and histograms asked for: the keep-histograms kernel path) is compared pixel by
// pixel; the scores path (nothing but silhouettes, group counts and Bhattacharyya asked for: the
// path of the benchmark and the tracker) by its scores. Two rules (docs/vulkan.md):
//   strict (default): bit-identical labels, depth (background included), group pixel counts,
//     histograms and silhouettes on both paths, Bhattacharyya within 1e-6 everywhere;
//   tolerant (devices that are not exact): label_agreement ≥ 0.999 with boundary_only,
//     depth_max_rel_err ≤ 1e-4, histograms and group counts exact wherever labels agree,
//     bc_max_abs_diff ≤ 1e-5, silhouettes within what the disagreeing pixels can change; on the
//     scores path, model pixels within 0.1% per item and Bhattacharyya within 1e-5 wherever the
//     group counts agree.
constexpr double kStrictBcTolerance = 1e-6;

// The first pixel (in item order, then row-major) whose labels or depths differ, so that a
// failure names a place to look at.
struct PixelDisagreement {
  bool any = false;
  int hypothesis = 0, view = 0, x = 0, y = 0;
  std::uint32_t reference_label = 0, test_label = 0;
  float reference_depth = 0.0f, test_depth = 0.0f;
};

struct VerifyComparison {
  // The full path.
  std::size_t items = 0;               // (hypothesis, view) images compared
  std::size_t pixels = 0;              // every pixel of every image
  std::size_t disagreeing = 0;         // pixels whose labels differ
  double label_agreement = 1.0;        // 1 − disagreeing / pixels
  bool boundary_only = true;           // every disagreeing pixel is next to a label edge of the reference
  std::size_t depth_differing = 0;     // pixels whose depth differs at all, background (0) included
  double depth_max_rel_err = 0.0;      // over pixels labelled alike and not background
  std::size_t histograms = 0;          // (item, group) histograms compared
  std::size_t histograms_exact = 0;
  double hist_exact_fraction = 1.0;
  bool hist_exact_where_labels_agree = true;   // exact for every group no disagreeing pixel touches
  double bc_max_abs_diff = 0.0;        // over groups whose histograms are identical (float rounding only)
  double bc_max_abs_diff_all = 0.0;    // over every group
  std::uint64_t silhouette_max_abs_diff = 0;   // largest difference of any silhouette statistic
  bool silhouette_within_disagreement = true;  // each difference bounded by what the item's disagreeing pixels can change
  bool group_pixels_exact_where_labels_agree = true;
  bool group_pixels_exact = true;      // every (item, group) count identical
  PixelDisagreement first_disagreement;

  // The scores path.
  std::size_t score_items = 0;
  std::uint64_t score_silhouette_max_abs_diff = 0;
  std::uint64_t score_group_pixels_max_abs_diff = 0;
  double score_model_pixels_max_rel_diff = 0.0;   // per item, against the reference's model pixels
  double score_bc_max_abs_diff = 0.0;             // over groups whose pixel counts agree
  double score_bc_max_abs_diff_all = 0.0;

  void merge(const VerifyComparison& other);
  bool meets_targets(bool strict) const;
};

// Full path: both results with labels and depth (histograms compared when both have them).
VerifyComparison compare_results(const BatchRequest& request, const BatchResult& reference, const BatchResult& test);
// Scores path: silhouettes, group pixel counts and Bhattacharyya only.
VerifyComparison compare_scores(const BatchRequest& request, const BatchResult& reference, const BatchResult& test);

struct VerifyOptions {
  std::filesystem::path bvh;     // a BVH file with a built-in body mapping
  int frame = 0;
  int batch = 64;                // hypotheses
  int views = 1;
  int width = 160, height = 120;
  double sigma_deg = 5.0;        // Gaussian perturbation of every rotation channel, degrees
  std::uint64_t seed = 1;
  int groups = 0;                // 0: one group per part; n: dense region r → r mod (n + 1), n = no group
  std::string device;            // Vulkan device name or index
  std::string reference = "embree";   // the reference backend: "embree" or "naive"
  bool validation = false;
  std::size_t max_chunk_items = 0;   // Vulkan chunk limit (0: device limits)
  int hypotheses_per_call = 0;   // 0: as many as the memory budget allows (at most 64 MiB of full-frame images)
  bool tolerant = false;         // judge by the tolerant rule instead of the strict one
  std::string path = "both";     // "full", "scores" or "both"
  std::size_t memory_budget = 0; // bytes of host memory verify may use; 0: a quarter of physical memory

  void validate() const;         // throws Error naming the bad option, or the memory a request would need
  bool full_path() const { return path != "scores"; }
  bool scores_path() const { return path != "full"; }
  std::size_t effective_memory_budget() const;
  std::size_t fixed_bytes() const;            // the scene's images, whatever the batch
  std::size_t bytes_per_hypothesis() const;   // both backends' results of one hypothesis
};

// The random batch verify renders: real poses from the BVH perturbed, cameras around the body,
// random observations (colour bins constant over 4×4 blocks, foreground, edge distances),
// random peaky reference histograms. Deterministic for a seed.
struct VerifyScene {
  BvhFile bvh;
  BodyModel body;
  std::vector<double> poses;      // batch × channel_count
  std::vector<Camera> cameras;
  std::vector<std::vector<std::uint16_t>> bins;
  std::vector<std::vector<std::uint8_t>> foreground, edges;
  std::vector<ViewObservation> observations;   // views into the images above
  RegionGroups groups;
  std::vector<float> reference;

  // Hypotheses [first, first + count) with every output asked for (the full path), or none
  // (the scores path).
  BatchRequest request(int first, int count, bool full = true) const;
};
VerifyScene make_verify_scene(const VerifyOptions& options);

struct VerifyReport {
  std::string backend;           // what produced the test results ("vulkan", or "embree" after a fallback)
  std::string device;
  std::string reference_backend, reference_device;
  // Where the Vulkan side's reductions ran ("kernel", or "host" on a CPU device:
  // VulkanOptions::reductions); empty after a fallback to Embree.
  std::string reductions;
  VerifyComparison comparison;
  std::vector<std::string> validation_messages;
  double test_ms = 0.0, reference_ms = 0.0;
};

// Renders the batch on the Vulkan renderer and on Embree and compares them.
VerifyReport run_verify(const VerifyOptions& options);

}  // namespace hypotrack
