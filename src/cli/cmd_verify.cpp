// hypotrack verify: the Vulkan renderer against the Embree reference on the same random batch.
#include <fmt/format.h>

#include <iostream>
#include <memory>
#include <string>

#include "cli/command.hpp"
#include "hypotrack/render/verify.hpp"
#include "hypotrack/util/error.hpp"
#include "hypotrack/util/paths.hpp"

namespace hypotrack::cli {
namespace {

bool passed(const VerifyOptions& o, const VerifyReport& r) {
  return r.comparison.meets_targets(!o.tolerant) && r.validation_messages.empty();
}

nlohmann::json to_json(const VerifyOptions& o, const VerifyReport& r) {
  const VerifyComparison& c = r.comparison;
  nlohmann::json j = {{"backend", r.backend},
                      {"device", r.device},
                      {"reference", r.reference_backend},
                      {"reductions", r.reductions},
                      {"rule", o.tolerant ? "tolerant" : "strict"},
                      {"path", o.path},
                      {"bvh", o.bvh.string()},
                      {"frame", o.frame},
                      {"batch", o.batch},
                      {"views", o.views},
                      {"width", o.width},
                      {"height", o.height},
                      {"sigma", o.sigma_deg},
                      {"seed", o.seed},
                      {"validation_messages", r.validation_messages.size()},
                      {"test_ms", r.test_ms},
                      {"reference_ms", r.reference_ms},
                      {"meets_targets", passed(o, r)}};
  if (o.full_path())
    j["full"] = {{"items", c.items},
                 {"pixels", c.pixels},
                 {"disagreeing_pixels", c.disagreeing},
                 {"label_agreement", c.label_agreement},
                 {"boundary_only", c.boundary_only},
                 {"depth_differing_pixels", c.depth_differing},
                 {"depth_max_rel_err", c.depth_max_rel_err},
                 {"hist_exact_fraction", c.hist_exact_fraction},
                 {"hist_exact_where_labels_agree", c.hist_exact_where_labels_agree},
                 {"group_pixels_exact", c.group_pixels_exact},
                 {"group_pixels_exact_where_labels_agree", c.group_pixels_exact_where_labels_agree},
                 {"bc_max_abs_diff", c.bc_max_abs_diff},
                 {"bc_max_abs_diff_all", c.bc_max_abs_diff_all},
                 {"silhouette_max_abs_diff", c.silhouette_max_abs_diff},
                 {"silhouette_within_disagreement", c.silhouette_within_disagreement}};
  if (const PixelDisagreement& d = c.first_disagreement; o.full_path() && d.any)
    j["full"]["first_disagreement"] = {{"hypothesis", d.hypothesis},   {"view", d.view},
                                       {"x", d.x},                     {"y", d.y},
                                       {"reference_label", d.reference_label}, {"test_label", d.test_label},
                                       {"reference_depth", d.reference_depth}, {"test_depth", d.test_depth}};
  if (o.scores_path())
    j["scores"] = {{"items", c.score_items},
                   {"silhouette_max_abs_diff", c.score_silhouette_max_abs_diff},
                   {"group_pixels_max_abs_diff", c.score_group_pixels_max_abs_diff},
                   {"model_pixels_max_rel_diff", c.score_model_pixels_max_rel_diff},
                   {"bc_max_abs_diff", c.score_bc_max_abs_diff},
                   {"bc_max_abs_diff_all", c.score_bc_max_abs_diff_all}};
  return j;
}

std::string to_text(const VerifyOptions& o, const VerifyReport& r) {
  const VerifyComparison& c = r.comparison;
  std::string text = fmt::format("verify: {} ({}{}) against {} — {} hypotheses x {} views at {}x{}, {} rule\n", r.device,
                                 r.backend, r.reductions.empty() ? "" : ", reductions on the " + r.reductions,
                                 r.reference_backend, o.batch, o.views, o.width, o.height,
                                 o.tolerant ? "tolerant" : "strict");
  if (o.full_path())
    text += fmt::format(
        "  full path (labels, depth, histograms)\n"
        "    pixels            {} ({} labels disagree, {} depths differ)\n"
        "    label agreement   {:.6f}  boundary only: {}\n"
        "    depth rel. error  {:.3g}\n"
        "    histograms exact  {:.6f}  (exact wherever labels agree: {})\n"
        "    group pixels      exact: {}  (wherever labels agree: {})\n"
        "    Bhattacharyya     max |diff| {:.3g} (identical histograms), {:.3g} (all)\n"
        "    silhouette        max |diff| {}  (within disagreement: {})\n",
        c.pixels, c.disagreeing, c.depth_differing, c.label_agreement, c.boundary_only, c.depth_max_rel_err,
        c.hist_exact_fraction, c.hist_exact_where_labels_agree, c.group_pixels_exact,
        c.group_pixels_exact_where_labels_agree, c.bc_max_abs_diff, c.bc_max_abs_diff_all, c.silhouette_max_abs_diff,
        c.silhouette_within_disagreement);
  if (const PixelDisagreement& d = c.first_disagreement; o.full_path() && d.any)
    text += fmt::format(
        "    first difference  hypothesis {} view {} pixel ({}, {}): label {:#x} / {:#x} (part {} / {}), depth {} / {}\n",
        d.hypothesis, d.view, d.x, d.y, d.reference_label, d.test_label, label_part(d.reference_label),
        label_part(d.test_label), d.reference_depth, d.test_depth);
  if (o.scores_path())
    text += fmt::format(
        "  scores path ({} items)\n"
        "    silhouette        max |diff| {}\n"
        "    group pixels      max |diff| {}\n"
        "    Bhattacharyya     max |diff| {:.3g} (equal counts), {:.3g} (all)\n",
        c.score_items, c.score_silhouette_max_abs_diff, c.score_group_pixels_max_abs_diff, c.score_bc_max_abs_diff,
        c.score_bc_max_abs_diff_all);
  text += fmt::format("  validation          {} messages\n  targets             {}\n", r.validation_messages.size(),
                      passed(o, r) ? "met" : "NOT met");
  return text;
}

const CommandRegistrar verify_registrar(50, [](CLI::App& app) {
  auto o = std::make_shared<VerifyOptions>();
  auto json = std::make_shared<bool>(false);
  auto* cmd = app.add_subcommand("verify", "Render one random batch on Vulkan and on Embree and compare them");
  cmd->add_option("--bvh", o->bvh, "BVH motion (default: the sample data/mocap/cmu_131_01_start_walk_stop.bvh)");
  cmd->add_option("--frame", o->frame, "frame of the motion the hypotheses perturb")->capture_default_str();
  cmd->add_option("--batch", o->batch, "hypotheses")->capture_default_str();
  cmd->add_option("--views", o->views, "views (cameras placed around the body)")->capture_default_str();
  cmd->add_option("--width", o->width, "image width")->capture_default_str();
  cmd->add_option("--height", o->height, "image height")->capture_default_str();
  cmd->add_option("--sigma", o->sigma_deg, "perturbation of every rotation channel, degrees")->capture_default_str();
  cmd->add_option("--seed", o->seed, "random seed")->capture_default_str();
  cmd->add_option("--groups", o->groups, "region groups (0: one per part)")->capture_default_str();
  cmd->add_option("--reference", o->reference, "reference backend: embree or naive")->capture_default_str();
  cmd->add_option("--device", o->device, "Vulkan device: name substring or index (hypotrack info lists them)");
  cmd->add_option("--chunk", o->max_chunk_items, "at most this many (hypothesis, view) items per dispatch (0: device limits)");
  cmd->add_flag("--validation", o->validation, "enable the Khronos validation layer; any message fails");
  cmd->add_flag("--tolerant", o->tolerant,
                "judge by the tolerant rule (labels 99.9%, boundary-only disagreement) instead of bit-identical results");
  cmd->add_option("--path", o->path, "kernel path: full (labels, depth, histograms), scores (the benchmark's) or both")
      ->capture_default_str();
  auto budget_mib = std::make_shared<std::size_t>(0);
  cmd->add_option("--memory-budget", *budget_mib, "host memory verify may use, MiB (0: a quarter of physical memory)");
  cmd->add_flag("--json", *json, "print one JSON object");
  cmd->callback([o, json, budget_mib] {
    o->memory_budget = *budget_mib << 20;
    if (o->bvh.empty()) o->bvh = hypotrack::data_dir() / "mocap" / "cmu_131_01_start_walk_stop.bvh";
    o->validate();
    std::cerr << fmt::format("verify: {} hypotheses x {} views at {}x{} from {} frame {}\n", o->batch, o->views,
                             o->width, o->height, o->bvh.string(), o->frame);
    const VerifyReport report = run_verify(*o);
    if (report.backend != "vulkan")
      throw Error(fmt::format("verify: the Vulkan renderer is unavailable (results came from {}); nothing to verify",
                              report.backend));
    emit(*json, to_json(*o, report), to_text(*o, report));
    if (!passed(*o, report))
      throw Error("verify: the Vulkan results miss the agreement targets (see the figures above)");
  });
});

}  // namespace
}  // namespace hypotrack::cli
