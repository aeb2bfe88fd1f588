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

nlohmann::json to_json(const VerifyOptions& o, const VerifyReport& r) {
  const VerifyComparison& c = r.comparison;
  return {{"backend", r.backend},
          {"device", r.device},
          {"reference", r.reference_backend},
          {"bvh", o.bvh.string()},
          {"frame", o.frame},
          {"batch", o.batch},
          {"views", o.views},
          {"width", o.width},
          {"height", o.height},
          {"sigma", o.sigma_deg},
          {"seed", o.seed},
          {"items", c.items},
          {"pixels", c.pixels},
          {"disagreeing_pixels", c.disagreeing},
          {"label_agreement", c.label_agreement},
          {"boundary_only", c.boundary_only},
          {"depth_max_rel_err", c.depth_max_rel_err},
          {"hist_exact_fraction", c.hist_exact_fraction},
          {"hist_exact_where_labels_agree", c.hist_exact_where_labels_agree},
          {"group_pixels_exact_where_labels_agree", c.group_pixels_exact_where_labels_agree},
          {"bc_max_abs_diff", c.bc_max_abs_diff},
          {"bc_max_abs_diff_all", c.bc_max_abs_diff_all},
          {"silhouette_max_abs_diff", c.silhouette_max_abs_diff},
          {"silhouette_within_disagreement", c.silhouette_within_disagreement},
          {"validation_messages", r.validation_messages.size()},
          {"vulkan_ms", r.test_ms},
          {"embree_ms", r.reference_ms},
          {"meets_targets", c.meets_targets() && r.validation_messages.empty()}};
}

std::string to_text(const VerifyOptions& o, const VerifyReport& r) {
  const VerifyComparison& c = r.comparison;
  return fmt::format(
      "verify: {} ({}) against {} — {} hypotheses x {} views at {}x{}\n"
      "  pixels            {} ({} disagree)\n"
      "  label agreement   {:.6f}  boundary only: {}\n"
      "  depth rel. error  {:.3g}\n"
      "  histograms exact  {:.6f}  (exact wherever labels agree: {})\n"
      "  Bhattacharyya     max |diff| {:.3g} (identical histograms), {:.3g} (all)\n"
      "  silhouette        max |diff| {}  (within disagreement: {})\n"
      "  validation        {} messages\n"
      "  targets           {}\n",
      r.device, r.backend, r.reference_backend, o.batch, o.views, o.width, o.height, c.pixels, c.disagreeing,
      c.label_agreement, c.boundary_only, c.depth_max_rel_err, c.hist_exact_fraction, c.hist_exact_where_labels_agree,
      c.bc_max_abs_diff, c.bc_max_abs_diff_all, c.silhouette_max_abs_diff, c.silhouette_within_disagreement,
      r.validation_messages.size(), c.meets_targets() && r.validation_messages.empty() ? "met" : "NOT met");
}

const CommandRegistrar registrar(50, [](CLI::App& app) {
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
  cmd->add_flag("--json", *json, "print one JSON object");
  cmd->callback([o, json] {
    if (o->bvh.empty()) o->bvh = hypotrack::data_dir() / "mocap" / "cmu_131_01_start_walk_stop.bvh";
    o->validate();
    std::cerr << fmt::format("verify: {} hypotheses x {} views at {}x{} from {} frame {}\n", o->batch, o->views,
                             o->width, o->height, o->bvh.string(), o->frame);
    const VerifyReport report = run_verify(*o);
    if (report.backend != "vulkan")
      throw Error(fmt::format("verify: the Vulkan renderer is unavailable (results came from {}); nothing to verify",
                              report.backend));
    emit(*json, to_json(*o, report), to_text(*o, report));
    if (!report.comparison.meets_targets() || !report.validation_messages.empty())
      throw Error("verify: the Vulkan results miss the agreement targets (see the figures above)");
  });
});

}  // namespace
}  // namespace hypotrack::cli
