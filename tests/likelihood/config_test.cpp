// The likelihood configuration: the shipped default file is the defaults, and bad files are
// refused naming the key.
#include "hypotrack/likelihood/config.hpp"

#include <gtest/gtest.h>

#include "hypotrack/util/error.hpp"

namespace hypotrack {
namespace {

std::string error_of(std::string_view text) {
  try {
    parse_likelihood_config(text, "test.yaml");
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(LikelihoodConfig, DefaultFileIsTheDefaults) {
  const LikelihoodConfig file = load_likelihood_config(std::string(HYPOTRACK_DATA_DIR) + "/likelihood/default.yaml");
  const LikelihoodConfig d;
  EXPECT_EQ(file.dynamic_weight, d.dynamic_weight);
  EXPECT_EQ(file.similarity, d.similarity);
  EXPECT_EQ(file.background_weight, d.background_weight);
  EXPECT_EQ(file.overlap_weight, d.overlap_weight);
  EXPECT_EQ(file.silhouette_weight, d.silhouette_weight);
  EXPECT_EQ(file.silhouette_sigma, d.silhouette_sigma);
  EXPECT_EQ(file.edge_weight, d.edge_weight);
  EXPECT_EQ(file.edge_lambda, d.edge_lambda);
  EXPECT_EQ(file.edge_sigma, d.edge_sigma);
  EXPECT_EQ(file.floor, d.floor);
  EXPECT_EQ(file.limit_weight, d.limit_weight);
  EXPECT_EQ(file.stabiliser_weight, d.stabiliser_weight);
  EXPECT_EQ(file.collision_weight, d.collision_weight);
  EXPECT_EQ(file.keypoint_weight, d.keypoint_weight);
  EXPECT_EQ(file.keypoint_sigma, d.keypoint_sigma);
  EXPECT_EQ(file.keypoint_min_confidence, d.keypoint_min_confidence);
  EXPECT_EQ(file.keypoint_gate, d.keypoint_gate);
  EXPECT_EQ(file.prefilter_margin, d.prefilter_margin);
  EXPECT_EQ(file.appearance.similarity, d.appearance.similarity);
  EXPECT_EQ(file.appearance.merge_k, d.appearance.merge_k);
  EXPECT_EQ(file.appearance.target_groups, d.appearance.target_groups);
  EXPECT_EQ(file.appearance.split_threshold, d.appearance.split_threshold);
  EXPECT_EQ(file.appearance.min_region_pixels, d.appearance.min_region_pixels);
  EXPECT_EQ(file.appearance.update_rate, d.appearance.update_rate);
  EXPECT_EQ(file.appearance.update_foreground, d.appearance.update_foreground);
  EXPECT_EQ(file.appearance.prior_table, d.appearance.prior_table);
}

TEST(LikelihoodConfig, ReadsKeysAndRefusesBadOnes) {
  const LikelihoodConfig c =
      parse_likelihood_config("edge_weight: 2\nsimilarity: chi2\nappearance:\n  update_rate: 0.5\n", "test.yaml");
  EXPECT_EQ(c.edge_weight, 2.0);
  EXPECT_EQ(c.similarity, Similarity::ChiSquare);
  EXPECT_EQ(c.appearance.update_rate, 0.5);
  EXPECT_EQ(c.dynamic_weight, 1.0);
  EXPECT_EQ(error_of("dynamic_wieght: 1\n"), "test.yaml:1: unknown key 'dynamic_wieght'");
  EXPECT_EQ(error_of("floor: 0.1\nappearance:\n  merge: 1\n"), "test.yaml:3: unknown key 'appearance.merge'");
  EXPECT_EQ(error_of("edge_weight: -1\n"), "test.yaml: likelihood config: edge_weight = -1 is out of range (>= 0)");
  EXPECT_EQ(error_of("prefilter_margin: -1\n"), "test.yaml: likelihood config: prefilter_margin = -1 is out of range (>= 0)");
  EXPECT_EQ(error_of("prefilter_margin: nan\n"), "test.yaml:1: 'prefilter_margin' must be a number");
  EXPECT_EQ(error_of("appearance:\n  update_rate: 2\n"),
            "test.yaml: likelihood config: appearance.update_rate = 2 is out of range ([0, 1])");
  EXPECT_EQ(error_of("similarity: cosine\n"), "test.yaml:1: 'similarity' must be bhattacharyya, intersection or chi2");
  EXPECT_EQ(error_of("edge_sigma: [1, 2]\n"), "test.yaml:1: 'edge_sigma' must be a number");
  EXPECT_NE(error_of("edge_sigma: [1, 2\n"), "");
  // Found by the likelihood_config fuzzer: a map as a key escaped as yaml-cpp's bad conversion.
  EXPECT_EQ(error_of("? [a]\n: 1\n"), "test.yaml:1: a key must be a plain name, not a map or a list");
  EXPECT_EQ(error_of("appearance:\n  ? {a: 1}\n  : 2\n"), "test.yaml:2: a key must be a plain name, not a map or a list");
  EXPECT_THROW(load_likelihood_config("/nonexistent/likelihood.yaml"), Error);
}

}  // namespace
}  // namespace hypotrack
