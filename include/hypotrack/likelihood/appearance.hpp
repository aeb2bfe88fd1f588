#pragma once
// Roberts' appearance model (§3.2): colour histograms of surface regions on the body model,
// collected from a pose rendered with label output, grouped by split/merge (eqs. 7–9) under a
// clothing-structure prior (Table 1), updated by eq. (12) from the best pose only.
#include <cstdint>
#include <filesystem>
#include <opencv2/core.hpp>
#include <span>
#include <string>
#include <vector>

#include "hypotrack/likelihood/config.hpp"
#include "hypotrack/render/renderer.hpp"

namespace hypotrack {

// p(b', ω' | b, ω) between two atomic regions (Table 1), read from a YAML data file
// (data/likelihood/clothing_prior.yaml): values for neighbours on one part, any two regions of
// one part, and pairs of part classes (part names without left_/right_).
struct ClothingPrior {
  double same_part_adjacent = 0.9;
  double same_part = 0.8;
  double other = 0.1;                      // any pair not listed
  struct Pair { std::string a, b; double prior; };
  std::vector<Pair> pairs;                 // part classes, symmetric
  // The prior between dense atomic regions a and b of `body`.
  double operator()(const BodyModel& body, int a, int b) const;
};
ClothingPrior load_clothing_prior(const std::filesystem::path& yaml);   // Errors name file and key
ClothingPrior default_clothing_prior();  // data_dir()/likelihood/clothing_prior.yaml

struct AppearanceSummary {
  int groups = 0;               // after this step
  int merges = 0, splits = 0;
  int observed_regions = 0;     // atomic regions with data this step
};

// One view of a pose rendered with labels, and the view's observation: the full-frame label
// image (observation width × height), background outside `roi`.
struct LabelledView {
  std::span<const std::uint32_t> labels;
  Roi roi;
  const ViewObservation* observation = nullptr;
};
// Views [0, observations.size()) of hypothesis 0 of a render with labels (RenderOutputs::labels),
// with their observations, in order. Views into `rendered`.
std::vector<LabelledView> labelled_views(const BatchResult& rendered, std::span<const ViewObservation> observations);

class AppearanceModel {
public:
  AppearanceModel(const AppearanceOptions& options, ClothingPrior prior);
  explicit AppearanceModel(const AppearanceOptions& options = {});   // prior from options.prior_table

  // From a pose's labels in every view (rendered by the caller): accumulates a histogram per atomic
  // region over foreground pixels, groups them (merge by eq. 9 from one group per region).
  AppearanceSummary initialise(const BodyModel& body, std::span<const LabelledView> views);
  // Eq. (12) H_t = c H'_t + (1 − c) H_{t−1} per group from the best pose's labels, then split (an atomic
  // region whose similarity to its group below split_threshold) and merge (eq. 9) among groups.
  AppearanceSummary update(const BodyModel& body, std::span<const LabelledView> views);
  // The same, rendering `frame` (channel values) in `views` with labels first.
  AppearanceSummary initialise(Renderer& renderer, const Skeleton& skeleton, const BodyModel& body,
                               std::span<const double> frame, std::span<const Camera> views,
                               std::span<const ViewObservation> observations);
  AppearanceSummary update(Renderer& renderer, const Skeleton& skeleton, const BodyModel& body,
                           std::span<const double> frame, std::span<const Camera> views,
                           std::span<const ViewObservation> observations);

  bool initialised() const { return groups_.group_count > 0; }
  const RegionGroups& groups() const { return groups_; }
  std::span<const float> reference() const { return reference_; }   // group_count × kColourBins, each sums to 1
  int group_count() const { return groups_.group_count; }
  const AppearanceOptions& options() const { return options_; }
  const AppearanceSummary& last_summary() const { return summary_; }

  // State for checkpoints.
  void write(cv::FileStorage& fs, const std::string& name) const;
  void read(const cv::FileNode& node);   // throws Error when the node does not hold a model
  std::size_t memory_bytes() const;

private:
  struct Observed;
  void collect(const BodyModel& body, std::span<const LabelledView> views, Observed& out) const;
  // `frame`'s labels in `views` (into scratch_).
  std::vector<LabelledView> render(Renderer& renderer, const Skeleton& skeleton, const BodyModel& body,
                                   std::span<const double> frame, std::span<const Camera> views,
                                   std::span<const ViewObservation> observations);
  int merge(const BodyModel& body);
  void fill_unseen(const BodyModel& body);

  AppearanceOptions options_;
  ClothingPrior prior_;
  RegionGroups groups_;
  std::vector<float> reference_;
  AppearanceSummary summary_;
  BatchResult scratch_;
};

}  // namespace hypotrack
