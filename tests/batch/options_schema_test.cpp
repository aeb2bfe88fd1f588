// The options schema (track/options_schema.hpp, batch/track_runner.hpp's visit_run_options):
// every field a manifest key, summary.json names each once, values read back as they were
// given, errors that name the key, and the defaults that depend on other options.
#include <gtest/gtest.h>

#include <set>

#include "hypotrack/batch/track_runner.hpp"
#include "hypotrack/util/error.hpp"

namespace hypotrack::batch {
namespace {

std::string error_of(const nlohmann::json& options) {
  try {
    (void)run_options(options);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

// A value of each field other than its default, as a manifest writes it.
nlohmann::json sample_options() {
  return {{"optimizer", "apf"},          {"optimizer-options", {{"layers", 3}}}, {"hypotheses", 40},
          {"work-size", "80x60"},        {"coarse-work-size", "40x30"},          {"coarse-work-fraction", 0.3}, {"scale", 0.25},
          {"foreground-at", "input"},    {"foreground-threshold", 4.5},          {"backend", "embree"},
          {"validation", true},          {"config", "l.yaml"},                   {"body", "b.yaml"},
          {"prior", "p.yaml"},           {"seed", 7},                            {"background-frames", 9},
          {"empty-frames", 3},           {"background", {"a.mp4", "b.mp4:0:5"}}, {"lost-view-foreground", 0.2},
          {"root-pivot", 0.3},           {"search-from-truth", true},            {"fit-shape", true},
          {"fit-shape-radii-only", true}, {"cameras", {"cam2", 1}},              {"overlays", false},
          {"png", true},                 {"on-bad-frame", "predict"},            {"max-error-mm", 300},
          {"keypoints", "detect"},       {"keypoint-model", "lightning"}, {"height", 1.8},
          {"lost-keypoint-residual", 0.3}, {"init-poses", {"m.bvh"}}};
}

TEST(OptionsSchema, EveryFieldIsAManifestKeyAndASummaryField) {
  const nlohmann::json sample = sample_options();
  RunOptions defaults;
  std::set<std::string> keys, summary_keys;
  visit_run_options(defaults, [&](const OptionField& f, const auto&) {
    EXPECT_TRUE(keys.insert(std::string(f.key)).second) << f.key << " twice";
    EXPECT_TRUE(summary_keys.insert(f.summary_key()).second) << f.summary_key() << " twice";
    EXPECT_TRUE(sample.contains(f.key)) << "no sample value for " << f.key;
    EXPECT_FALSE(f.help.empty()) << f.key;
  });
  EXPECT_EQ(keys.size(), sample.size());
  // A manifest's map sets every field; summary.json gives each back as it was given (the
  // summary's form of a value: sizes as [W, H], cameras as names).
  auto given = sample;
  given.erase("coarse-work-size");   // c2f only
  given.erase("empty-frames");       // not with background
  const RunOptions o = run_options(given);
  const nlohmann::json summary = options_json([&](auto&& visit) { visit_run_options(o, visit); });
  EXPECT_EQ(summary.size(), keys.size());
  EXPECT_EQ(summary["optimizer"], "apf");
  EXPECT_EQ(summary["work_size"], nlohmann::json::array({80, 60}));
  EXPECT_EQ(summary["foreground_at"], "input");
  EXPECT_EQ(summary["foreground_threshold"], 4.5);
  EXPECT_EQ(summary["seed"], 7);
  EXPECT_EQ(summary["background"], nlohmann::json::array({"a.mp4", "b.mp4:0:5"}));
  EXPECT_EQ(summary["fit_shape_radii_only"], true);
  EXPECT_EQ(summary["cameras"], nlohmann::json::array({"cam2", "1"}));
  EXPECT_EQ(summary["on_bad_frame"], "predict");
  EXPECT_EQ(summary["hypotheses_option"], 40);
  // Each key alone sets its field (unless the sample is the default).
  const nlohmann::json default_summary = options_json([&](auto&& visit) { visit_run_options(defaults, visit); });
  for (const auto& [key, value] : sample.items()) {
    RunOptions one;
    read_options(nlohmann::json{{key, value}}, [&](auto&& visit) { visit_run_options(one, visit); });
    const nlohmann::json other = options_json([&](auto&& visit) { visit_run_options(one, visit); });
    bool is_default = false;
    visit_run_options(defaults, [&](const OptionField& f, const auto& v) { is_default |= f.key == key && option_value(v) == value; });
    if (!is_default) EXPECT_NE(other, default_summary) << key << " changes nothing";
  }
}

TEST(OptionsSchema, ErrorsNameTheOption) {
  EXPECT_EQ(error_of({{"backend", "cuda"}}), "backend: 'cuda' is not one of auto, vulkan, embree");
  EXPECT_EQ(error_of({{"hypotheses", "many"}}), "hypotheses: expected an integer");
  EXPECT_EQ(error_of({{"optimizer", "pso"}, {"hypotheses", -5}}), "hypotheses: -5 must be in [0, 100000]");
  EXPECT_EQ(error_of({{"root-pivot", 2}}), "root-pivot: 2 must be in [0, 1]");
  EXPECT_EQ(error_of({{"scale", 0}}), "scale: 0 must be in (0, 1]");
  EXPECT_EQ(error_of({{"foreground-threshold", -1}}), "foreground-threshold: -1 must be > 0");
  EXPECT_EQ(error_of({{"seed", -1}}), "seed: expected a non-negative integer");
  EXPECT_EQ(error_of({{"work-size", "0x10"}}), "work-size '0x10': expected WxH with W, H > 0 (e.g. 640x480)");
  EXPECT_EQ(error_of({{"on-bad-frame", "skip"}}), "on-bad-frame: 'skip' is not one of stop, predict");
  EXPECT_EQ(error_of({{"max-error-mm", -3}}), "max-error-mm: -3 must be at least 0");
  EXPECT_EQ(error_of({{"cameras", "cam1"}}), "cameras: expected a list of camera names or numbers");
  EXPECT_EQ(error_of({{"fit-shape", 1}}), "fit-shape: expected true or false");
  EXPECT_EQ(error_of({{"optimizer-options", "[1]"}}), "optimizer-options: expected a map of the optimiser's Options fields");
  EXPECT_EQ(error_of({{"coarse-work-size", "40x30"}, {"optimizer", "apf"}}), "coarse-work-size: for c2f only (the optimizer is apf)");
  EXPECT_EQ(error_of({{"empty-frames", 3}, {"background", {"a.mp4"}}}),
            "empty-frames: give empty-frames or background (the empty scene), not both");
  EXPECT_EQ(error_of({{"wings", 2}}).rfind("wings: unknown option (expected optimizer, optimizer-options, hypotheses,", 0), 0u);
  EXPECT_EQ(error_of(nlohmann::json::array()), "options: expected a map of track options");
}

// The empty scene's threshold is a default: an explicit threshold overrides it, with or
// without `background`; fit-shape-radii-only fits the shape without fit-shape.
TEST(OptionsSchema, DefaultsThatFollowOtherOptionsGiveWayToExplicitValues) {
  const double plain = BackgroundOptions{}.threshold;
  EXPECT_EQ(run_options(nlohmann::json::object()).options.foreground_threshold_used(), plain);
  EXPECT_EQ(run_options({{"background", {"a.mp4"}}}).options.foreground_threshold_used(), TrackerOptions::k_scene_foreground_threshold);
  EXPECT_EQ(run_options({{"background", {"a.mp4"}}, {"foreground-threshold", 4.0}}).options.foreground_threshold_used(), 4.0);
  EXPECT_EQ(run_options({{"foreground-threshold", 6.0}}).options.foreground_threshold_used(), 6.0);
  const RunOptions radii = run_options({{"fit-shape-radii-only", true}});
  EXPECT_TRUE(radii.options.fits_shape());
  EXPECT_FALSE(radii.options.shape_fit.lengths);
  EXPECT_FALSE(run_options({{"fit-shape", false}}).options.fits_shape());
  // The tracker's part alone (bench --track) reads the same way.
  EXPECT_EQ(tracker_options({{"seed", 9}, {"root-pivot", 0.5}}).root_pivot, 0.5);
}

}  // namespace
}  // namespace hypotrack::batch
