#pragma once
// The one table of the tracker's options. visit_tracker_options() hands each field of a
// TrackerOptions to a visitor with its OptionField: the kebab-case key (the `track` flag
// without "--", the manifest key, `bench --track-<key>`), summary.json's name, the help text
// and what it accepts (choices or a range). From it come the CLI flags (cli/schema_options.hpp),
// the manifest's keys and their errors (read_options), summary.json's option fields
// (options_json) and the range and choice checks of validate(). A field's default is its
// initialiser in the struct and nowhere else: help texts and docs read it from a
// default-constructed struct.
#include <cstdint>
#include <fmt/format.h>
#include <filesystem>
#include <limits>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "hypotrack/track/tracker.hpp"
#include "hypotrack/util/error.hpp"
#include "hypotrack/util/limits.hpp"

namespace hypotrack {

struct OptionRange {
  double min = -std::numeric_limits<double>::infinity(), max = std::numeric_limits<double>::infinity();
  bool min_open = false, max_open = false;   // (min, …] rather than [min, …]
};

struct OptionField {
  std::string_view key;                    // kebab-case
  std::string_view help;
  std::vector<std::string_view> choices = {};   // a string field: one of these
  std::optional<OptionRange> range = {};   // a number field: within this
  std::string_view summary = {};           // summary.json's key; empty: the key in snake_case
  bool bench = true;                       // `bench --track` takes it (false: an input bench makes itself)
  std::string summary_key() const;
};

// A bool that the options hold negated (the flag turns the struct's field off).
struct Negated {
  bool& value;
};
struct ConstNegated {
  const bool& value;
};

// Every field of TrackerOptions the options schema knows; `o` a TrackerOptions or a const one.
template <class O, class Visit>
void visit_tracker_options(O& o, Visit&& visit) {
  using NegatedT = std::conditional_t<std::is_const_v<O>, ConstNegated, Negated>;
  visit(OptionField{"optimizer", "the optimiser (docs/tracking.md, Optimisers)", {"c2f", "apf", "condensation", "pso"}}, o.optimizer);
  visit(OptionField{"optimizer-options", "the optimiser's Options fields as a JSON object (a map in a manifest)"}, o.optimizer_options);
  visit(OptionField{"hypotheses", "particles of apf, condensation or pso (0: the optimiser's own)", {}, OptionRange{0, kMaxHypotheses},
                    "hypotheses_option"},
        o.hypotheses);
  visit(OptionField{"work-size", "working size WxH (default: scale × the calibrated size)"}, o.work_size);
  visit(OptionField{"coarse-work-size",
                    "c2f: score the sampling levels, gradient search and first CMA-ES generations at this smaller size WxH "
                    "(unset: coarse-work-fraction of the working size)"},
        o.coarse_work_size);
  visit(OptionField{"coarse-work-fraction",
                    "c2f: the coarse size as this fraction of the working size, without coarse-work-size (0: none; none "
                    "either where it would hold fewer than 10,000 pixels)",
                    {}, OptionRange{0, 1}},
        o.coarse_work_fraction);
  visit(OptionField{"scale", "the working size as this fraction of the calibrated size, without work-size", {}, OptionRange{0, 1, true}},
        o.scale);
  visit(OptionField{"foreground-at", "p_f at the 'input' size, area-averaged to the working size, or at the 'work' size",
                    {"work", "input"}},
        o.foreground_at);
  visit(OptionField{"foreground-threshold",
                    "background model: the Mahalanobis distance at which p_f = 1/2 (docs/observation.md; unset: 3.5, or 5.5 "
                    "with background)",
                    {}, OptionRange{0, std::numeric_limits<double>::infinity(), true}},
        o.foreground_threshold);
  visit(OptionField{"backend", "the renderer", {"auto", "vulkan", "embree"}}, o.backend);
  visit(OptionField{"validation", "the Vulkan validation layer (tests)"}, o.validation);
  visit(OptionField{"config", "likelihood configuration YAML (docs/likelihood.md)"}, o.config);
  visit(OptionField{"body", "body mapping YAML: parts, radii, DOFs and limits (default: the skeleton family's built-in; docs/body_model.md)"},
        o.body);
  visit(OptionField{"prior", "a PCA motion prior (hypotrack prior learn) instead of constant velocity"}, o.prior);
  visit(OptionField{"seed", "seed of the sequence's generator"}, o.seed);
  visit(OptionField{"background-frames", "frames spread over the clip (or the empty scene) the background is learned from", {},
                    OptionRange{1}, {}, false},
        o.background_frames);
  visit(OptionField{"empty-frames", "the videos open with N frames without the person (synth --empty-frames): the background's mean",
                    {}, OptionRange{0}, {}, false},
        o.empty_frames);
  visit(OptionField{"background",
                    "the empty scene, one per video in its order: a video, image, or image folder or pattern, or FILE:A:B[:STEP] "
                    "(not with empty-frames)",
                    {}, {}, {}, false},
        o.background);
  visit(OptionField{"lost-view-foreground",
                    "a view whose mean p_f under the model is below this has lost the person and sits the frame out", {},
                    OptionRange{0, 1, false, true}},
        o.lost_view_foreground);
  visit(OptionField{"lost-keypoint-residual",
                    "the lost-track test: an estimate whose keypoints lie farther than this (× the person's image height; the "
                    "lower median over the views, so most views must disagree) from the detections has lost the person; "
                    "the frame re-initialises", {},
                    OptionRange{0, 10, true, false}},
        o.lost_keypoint_residual);
  visit(OptionField{"root-pivot", "turn the root's rotations about this fraction of the torso's axis (0: the pelvis)", {},
                    OptionRange{0, 1}},
        o.root_pivot);
  visit(OptionField{"search-from-truth",
                    "diagnostics, with the true motion (track --truth): start every frame's search from its true pose, no velocity",
                    {}, {}, {}, false},
        o.search_from_truth);
  visit(OptionField{"fit-shape",
                    "fit the primitives' radii, lengths and placement to the first frame's silhouettes in all views "
                    "(docs/tracking.md; no-fit-shape: the mapping's shapes)"},
        o.fit_shape);
  visit(OptionField{"fit-shape-radii-only", "fit-shape, but the radii only (lengths and placement as the mapping gives them)"},
        NegatedT{o.shape_fit.lengths});
}

// Reading a value (a manifest's, or a flag's as JSON) into a field; errors name the key.
void read_option(const nlohmann::json& value, const OptionField& field, std::string& out);
void read_option(const nlohmann::json& value, const OptionField& field, int& out);
void read_option(const nlohmann::json& value, const OptionField& field, std::uint64_t& out);
void read_option(const nlohmann::json& value, const OptionField& field, double& out);
void read_option(const nlohmann::json& value, const OptionField& field, std::optional<double>& out);
void read_option(const nlohmann::json& value, const OptionField& field, bool& out);
void read_option(const nlohmann::json& value, const OptionField& field, Negated out);
void read_option(const nlohmann::json& value, const OptionField& field, cv::Size& out);
void read_option(const nlohmann::json& value, const OptionField& field, nlohmann::json& out);
void read_option(const nlohmann::json& value, const OptionField& field, std::filesystem::path& out);
void read_option(const nlohmann::json& value, const OptionField& field, std::vector<std::filesystem::path>& out);
void read_option(const nlohmann::json& value, const OptionField& field, std::vector<std::string>& out);

// A field's value as summary.json holds it (empty files and lists, and unset sizes, as null).
nlohmann::json option_value(const std::string& v);
nlohmann::json option_value(int v);
nlohmann::json option_value(std::uint64_t v);
nlohmann::json option_value(double v);
nlohmann::json option_value(const std::optional<double>& v);
nlohmann::json option_value(bool v);
nlohmann::json option_value(ConstNegated v);
nlohmann::json option_value(Negated v);
nlohmann::json option_value(const cv::Size& v);
nlohmann::json option_value(const nlohmann::json& v);
nlohmann::json option_value(const std::filesystem::path& v);
nlohmann::json option_value(const std::vector<std::filesystem::path>& v);
nlohmann::json option_value(const std::vector<std::string>& v);

// The field's choices and range, with the message "key: ...".
void check_option(const OptionField& field, const std::string& v);
void check_option(const OptionField& field, double v);
void check_option(const OptionField& field, const std::optional<double>& v);
template <class T>
void check_option(const OptionField& field, const T& v) {
  if constexpr (std::is_integral_v<T> && !std::is_same_v<T, bool>) check_option(field, static_cast<double>(v));
}

// Every key a visitor visits, in order (for "unknown option" messages).
template <class Visitor>
std::vector<std::string_view> option_keys(Visitor&& visit_all) {
  std::vector<std::string_view> keys;
  visit_all([&](const OptionField& f, const auto&) { keys.push_back(f.key); });
  return keys;
}

// Sets the fields an object of options names (key → value); an unknown key is an Error naming
// it and listing the keys. `visit_all(visitor)` visits the fields of the options to set.
template <class Visitor>
void read_options(const nlohmann::json& given, Visitor&& visit_all) {
  if (!given.is_object()) throw Error("options: expected a map of track options");
  for (const auto& item : given.items()) {   // not a structured binding: clang 14 cannot capture one
    const std::string& key = item.key();
    const nlohmann::json& value = item.value();
    bool found = false;
    visit_all([&](const OptionField& f, auto&& member) {
      if (f.key != key) return;
      found = true;
      read_option(value, f, member);
    });
    if (!found) {
      std::string keys;
      for (const auto k : option_keys(visit_all)) keys += fmt::format("{}{}", keys.empty() ? "" : ", ", k);
      throw Error(fmt::format("{}: unknown option (expected {})", key, keys));
    }
  }
}

// summary.json's option fields, by each field's summary key.
template <class Visitor>
nlohmann::json options_json(Visitor&& visit_all) {
  nlohmann::json out = nlohmann::json::object();
  visit_all([&](const OptionField& f, const auto& member) { out[f.summary_key()] = option_value(member); });
  return out;
}

// The tracker's options a map of key → value sets (a manifest's, or `track`'s and `bench
// --track`'s flags as JSON), on top of the defaults; not yet validated.
TrackerOptions tracker_options(const nlohmann::json& given);

}  // namespace hypotrack
