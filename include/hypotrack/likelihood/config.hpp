#pragma once
// Every cue, weight and constant of the likelihood in one place, with the defaults of
// data/likelihood/default.yaml (docs/likelihood.md documents each key). The log-likelihood of a
// hypothesis is Σ over views of Σ over cues of weight × log p_cue, plus the log priors.
#include <filesystem>
#include <string>
#include <string_view>

namespace hypotrack {

enum class Similarity { Bhattacharyya, Intersection, ChiSquare };
std::string_view similarity_name(Similarity s);            // "bhattacharyya", "intersection", "chi2"

struct AppearanceOptions {
  Similarity similarity = Similarity::Bhattacharyya;   // S in the grouping (eqs. 8–9)
  double merge_k = 0.6;            // K of eq. (9): merge when S > K / prior
  int target_groups = 0;           // > 0: merge by best S·prior until this many groups remain (Fig. 7)
  double split_threshold = 0.3;    // split an atomic region off when S(its histogram, its group's) falls below
  int min_region_pixels = 4;       // atomic regions with fewer foreground pixels have no data this frame
  double update_rate = 0.2;        // c of eq. (12)
  double update_foreground = 0.5;  // only pixels with p_f ≥ this (far enough from the background) update
  std::string prior_table;         // clothing-structure prior (Table 1); empty: data/likelihood/clothing_prior.yaml
  void validate() const;
};

struct LikelihoodConfig {
  // Cue weights: exponents of each cue in the product; 0 turns a cue off.
  double dynamic_weight = 1.0;     // p_dynamic, eq. (6)
  Similarity similarity = Similarity::Bhattacharyya;   // S in eq. (6)
  double background_weight = 1.0;  // p_background, eq. (11)
  double overlap_weight = 1.0;     // Crombag eq. (5.1): 1 − Σ_V (1 − fg) / |V|
  double silhouette_weight = 0.0;  // Jaeggli eqs. (8)–(9): exp(−ln(BC)² / 2σ²)
  double silhouette_sigma = 0.3;
  double edge_weight = 0.0;        // Menezes §2.1: exp(−λ D² / 2σ²), D = mean edge distance on the outline
  double edge_lambda = 1.0;
  double edge_sigma = 4.0;         // pixels
  double keypoint_weight = 1.0;    // − w × the keypoint cost (likelihood/keypoint_cue.hpp), per view with detections
  double keypoint_sigma = 0.1;     // its Geman–McClure scale, a fraction of the person's image height
  double keypoint_min_confidence = 0.3;   // detections below it are missing
  double keypoint_gate = 0.25;     // the tracker drops a detection farther than this (× the person's height)
                                   // from where the last estimate projects: another person, or the detector lost
  // The scorer's pre-filter, in log-likelihood units: a hypothesis whose render-free terms
  // (keypoints, priors) lie more than this below the best of its batch is not rendered. 0: every
  // hypothesis is rendered (docs/performance.md, "Renders per frame": what it saves).
  double prefilter_margin = 0.5;
  double floor = 1e-6;             // probabilities are clamped here before the log
  // Priors (need a pose space; in log units).
  double limit_weight = 0.01;      // − w Σ (degrees past the limit)²: Roberts' quadratic ramp
  double stabiliser_weight = 0.0;  // − λ_st ||x_def − x||² (Menezes §2.4), degrees and metres
  double collision_weight = 0.0;   // − λ_co Σ penetration² (metres) of non-adjacent capsules (off: the
                                   // primitives are fatter than a real body, so real contact poses intersect)
  AppearanceOptions appearance;
  void validate() const;           // throws Error naming the key
};

// Reads a YAML file of the keys above (docs/likelihood.md); missing keys keep their defaults,
// unknown keys and out-of-range values are Errors naming the file and the key.
LikelihoodConfig load_likelihood_config(const std::filesystem::path& yaml);
LikelihoodConfig parse_likelihood_config(std::string_view text, const std::filesystem::path& name_for_errors);

}  // namespace hypotrack
