#include "hypotrack/likelihood/config.hpp"

#include <cmath>
#include <fmt/format.h>
#include <functional>
#include <map>
#include <optional>
#include <yaml-cpp/yaml.h>

#include "hypotrack/util/error.hpp"
#include "hypotrack/util/text_file.hpp"
#include "util/yaml_key.hpp"

namespace hypotrack {
namespace {

void need(bool ok, const char* key, double value, const char* range) {
  if (!ok) throw Error(fmt::format("likelihood config: {} = {} is out of range ({})", key, value, range));
}

std::optional<Similarity> parse_similarity(const std::string& s) {
  if (s == "bhattacharyya") return Similarity::Bhattacharyya;
  if (s == "intersection") return Similarity::Intersection;
  if (s == "chi2") return Similarity::ChiSquare;
  return std::nullopt;
}

}  // namespace

std::string_view similarity_name(Similarity s) {
  switch (s) {
    case Similarity::Bhattacharyya: return "bhattacharyya";
    case Similarity::Intersection: return "intersection";
    case Similarity::ChiSquare: return "chi2";
  }
  return "?";
}

void AppearanceOptions::validate() const {
  need(merge_k > 0.0 && merge_k <= 1.0, "appearance.merge_k", merge_k, "(0, 1]");
  need(target_groups >= 0, "appearance.target_groups", target_groups, ">= 0");
  need(split_threshold >= 0.0 && split_threshold < 1.0, "appearance.split_threshold", split_threshold, "[0, 1)");
  need(min_region_pixels >= 1, "appearance.min_region_pixels", min_region_pixels, ">= 1");
  need(update_rate >= 0.0 && update_rate <= 1.0, "appearance.update_rate", update_rate, "[0, 1]");
  need(update_foreground >= 0.0 && update_foreground <= 1.0, "appearance.update_foreground", update_foreground, "[0, 1]");
}

void LikelihoodConfig::validate() const {
  const auto weight = [](double w, const char* key) { need(w >= 0.0 && std::isfinite(w), key, w, ">= 0"); };
  weight(dynamic_weight, "dynamic_weight");
  weight(background_weight, "background_weight");
  weight(overlap_weight, "overlap_weight");
  weight(silhouette_weight, "silhouette_weight");
  weight(edge_weight, "edge_weight");
  weight(edge_lambda, "edge_lambda");
  weight(limit_weight, "limit_weight");
  weight(stabiliser_weight, "stabiliser_weight");
  weight(collision_weight, "collision_weight");
  weight(keypoint_weight, "keypoint_weight");
  need(keypoint_sigma > 0.0 && keypoint_sigma <= 1.0, "keypoint_sigma", keypoint_sigma, "(0, 1]");
  need(keypoint_min_confidence >= 0.0 && keypoint_min_confidence <= 1.0, "keypoint_min_confidence",
       keypoint_min_confidence, "[0, 1]");
  need(keypoint_gate > 0.0 && std::isfinite(keypoint_gate), "keypoint_gate", keypoint_gate, "> 0");
  need(prefilter_margin >= 0.0 && std::isfinite(prefilter_margin), "prefilter_margin", prefilter_margin, ">= 0");
  need(silhouette_sigma > 0.0, "silhouette_sigma", silhouette_sigma, "> 0");
  need(edge_sigma > 0.0, "edge_sigma", edge_sigma, "> 0");
  need(floor > 0.0 && floor < 1.0, "floor", floor, "(0, 1)");
  appearance.validate();
}

LikelihoodConfig parse_likelihood_config(std::string_view text, const std::filesystem::path& name) {
  const YAML::Node root = load_yaml(text, name);
  LikelihoodConfig config;
  if (root.IsNull()) return config;
  if (!root.IsMap()) fail_at(name, root.Mark().line + 1, "expected a map of likelihood settings");
  using Setter = std::function<void(const YAML::Node&, const std::string&)>;
  const auto number = [&](double& field) -> Setter {
    return [&field, &name](const YAML::Node& node, const std::string& key) {
      double v = 0.0;
      if (!node.IsScalar() || !YAML::convert<double>::decode(node, v) || !std::isfinite(v))
        fail_at(name, node.Mark().line + 1, fmt::format("'{}' must be a number", key));
      field = v;
    };
  };
  const auto integer = [&](int& field) -> Setter {
    return [&field, &name](const YAML::Node& node, const std::string& key) {
      int v = 0;
      if (!node.IsScalar() || !YAML::convert<int>::decode(node, v))
        fail_at(name, node.Mark().line + 1, fmt::format("'{}' must be an integer", key));
      field = v;
    };
  };
  const auto similarity = [&](Similarity& field) -> Setter {
    return [&field, &name](const YAML::Node& node, const std::string& key) {
      const auto s = node.IsScalar() ? parse_similarity(node.Scalar()) : std::nullopt;
      if (!s) fail_at(name, node.Mark().line + 1, fmt::format("'{}' must be bhattacharyya, intersection or chi2", key));
      field = *s;
    };
  };
  AppearanceOptions& a = config.appearance;
  const std::map<std::string, Setter> top = {
      {"dynamic_weight", number(config.dynamic_weight)},
      {"similarity", similarity(config.similarity)},
      {"background_weight", number(config.background_weight)},
      {"overlap_weight", number(config.overlap_weight)},
      {"silhouette_weight", number(config.silhouette_weight)},
      {"silhouette_sigma", number(config.silhouette_sigma)},
      {"edge_weight", number(config.edge_weight)},
      {"edge_lambda", number(config.edge_lambda)},
      {"edge_sigma", number(config.edge_sigma)},
      {"keypoint_weight", number(config.keypoint_weight)},
      {"keypoint_sigma", number(config.keypoint_sigma)},
      {"keypoint_min_confidence", number(config.keypoint_min_confidence)},
      {"keypoint_gate", number(config.keypoint_gate)},
      {"prefilter_margin", number(config.prefilter_margin)},
      {"floor", number(config.floor)},
      {"limit_weight", number(config.limit_weight)},
      {"stabiliser_weight", number(config.stabiliser_weight)},
      {"collision_weight", number(config.collision_weight)},
  };
  const std::map<std::string, Setter> appearance = {
      {"similarity", similarity(a.similarity)},
      {"merge_k", number(a.merge_k)},
      {"target_groups", integer(a.target_groups)},
      {"split_threshold", number(a.split_threshold)},
      {"min_region_pixels", integer(a.min_region_pixels)},
      {"update_rate", number(a.update_rate)},
      {"update_foreground", number(a.update_foreground)},
      {"prior_table",
       [&](const YAML::Node& node, const std::string& key) {
         if (!node.IsScalar()) fail_at(name, node.Mark().line + 1, fmt::format("'{}' must be a file name", key));
         std::filesystem::path p = node.Scalar();
         a.prior_table = (p.is_relative() ? name.parent_path() / p : p).string();
       }},
  };
  for (const auto& item : root) {
    const std::string key = yaml_key(item.first, name);
    if (key == "appearance") {
      if (!item.second.IsMap()) fail_at(name, item.second.Mark().line + 1, "'appearance' must be a map");
      for (const auto& sub : item.second) {
        const std::string subkey = yaml_key(sub.first, name);
        const auto it = appearance.find(subkey);
        if (it == appearance.end())
          fail_at(name, sub.first.Mark().line + 1, fmt::format("unknown key 'appearance.{}'", subkey));
        it->second(sub.second, "appearance." + subkey);
      }
      continue;
    }
    const auto it = top.find(key);
    if (it == top.end()) fail_at(name, item.first.Mark().line + 1, fmt::format("unknown key '{}'", key));
    it->second(item.second, key);
  }
  try {
    config.validate();
  } catch (const Error& e) {
    fail_at(name, 0, e.what());
  }
  return config;
}

LikelihoodConfig load_likelihood_config(const std::filesystem::path& yaml) {
  return parse_likelihood_config(read_text_file(yaml, text_kind::kLikelihoodConfig), yaml);
}

}  // namespace hypotrack
