// hypotrack eval: accuracy of an estimate (markers or a tracked BVH) against synth's ground truth.
#include <fmt/format.h>
#include <limits>

#include <iostream>
#include <memory>
#include <string>

#include "cli/command.hpp"
#include "cli/plot.hpp"
#include "hypotrack/eval/eval.hpp"
#include "hypotrack/io/bvh.hpp"
#include "hypotrack/io/calibration.hpp"
#include "hypotrack/model/body_model.hpp"
#include "hypotrack/track/marker_fit.hpp"
#include "hypotrack/track/track_output.hpp"
#include "hypotrack/util/atomic_file.hpp"
#include "hypotrack/util/error.hpp"
#include "hypotrack/util/text_file.hpp"

namespace hypotrack::cli {
namespace {

struct EvalCommandOptions {
  std::filesystem::path truth, estimate, plot, calib;
  std::string camera;
  int oracle = -1;
  bool json = false;
};

struct Oracle {
  MarkerSequence truth, fitted, unfitted;   // the truth from frame `base` on; its 22-DOF fit; its own 22 values
};

// The truth's frames from `base` on, each fitted in the body's Roberts 22-DOF space with every
// other channel at frame `base`'s values (as the tracker holds them), starting from the truth's
// own values of those DOFs.
Oracle oracle(const std::filesystem::path& truth_path, int base) {
  const std::filesystem::path bvh_path = truth_path.extension() == ".bvh" ? truth_path : truth_path / "truth.bvh";
  const BvhFile bvh = read_bvh(bvh_path);
  const MarkerSequence truth =
      truth_path.extension() == ".bvh" ? bvh_marker_sequence(bvh, bvh_path.string()) : read_marker_sequence(truth_path);
  if (base < 0 || base >= bvh.motion.frame_count)
    throw Error(fmt::format("{}: --oracle {}: the file has frames 0 to {}", bvh_path.string(), base, bvh.motion.frame_count - 1));
  const BodyModel body = build_body_model(bvh.skeleton);
  const PoseSpace pose = roberts22_pose_space(body, bvh.motion.frame(base));
  Oracle o;
  o.truth.source = truth.source;
  o.fitted.source = o.unfitted.source = bvh_path.string() + " (22-DOF oracle)";
  std::vector<double> own(static_cast<std::size_t>(pose.size())), frame(pose.base.size());
  for (std::size_t k = 0; k < truth.frames.size(); ++k) {
    const int f = truth.frames[k];
    if (f < base) continue;
    if (f >= bvh.motion.frame_count) throw Error(fmt::format("{}: has no frame {} of {}", bvh_path.string(), f, truth.source));
    pose.from_frame(bvh.motion.frame(f), own);
    pose.to_frame(own, frame);
    const std::vector<double> fit = fit_pose_to_markers(bvh.skeleton, body, pose, truth.markers[k], own);
    for (MarkerSequence* s : {&o.truth, &o.fitted, &o.unfitted}) s->frames.push_back(f);
    o.truth.markers.push_back(truth.markers[k]);
    o.unfitted.markers.push_back(humaneva_markers(bvh.skeleton, body, frame));
    pose.to_frame(fit, frame);
    o.fitted.markers.push_back(humaneva_markers(bvh.skeleton, body, frame));
  }
  if (o.truth.frames.empty()) throw Error(fmt::format("{}: no frame from --oracle {} on", truth.source, base));
  return o;
}

// Marker indices (humaneva_marker_names order) of the plot's joint groups.
struct JointGroup {
  const char* name;
  std::vector<int> markers;
};
const std::vector<JointGroup> kGroups{{"trunk and head", {0, 1, 2, 7, 8, 13, 14}}, {"arms", {9, 10, 11, 12}}, {"legs", {3, 4, 5, 6}}};

std::filesystem::path default_plot(const std::filesystem::path& estimate) {
  if (is_folder(estimate)) return estimate / "eval.png";
  return estimate.parent_path() / (estimate.stem().string() + "_eval.png");
}

const CommandRegistrar eval_registrar(80, [](CLI::App& app) {
  auto o = std::make_shared<EvalCommandOptions>();
  auto* cmd = app.add_subcommand("eval", "Accuracy of an estimate against ground truth: MPJPE, PA-MPJPE, PCK on the 15 HumanEva markers");
  cmd->add_option("--truth", o->truth, "synth output folder (markers.jsonl, truth.bvh), or a markers .jsonl / .trc / truth .bvh")->required();
  auto* estimate_option = cmd->add_option("--estimate", o->estimate,
                                          "track output folder (frames.jsonl) or markers .jsonl / .trc (HumanEva marker names), or a tracked .bvh");
  cmd->add_option("--oracle", o->oracle,
                  "instead of --estimate: the truth (its truth.bvh) fitted to its own markers in Roberts' 22 DOFs, every other "
                  "channel at this frame's values (the tracker's first frame): the lowest error a 22-DOF tracker can reach")
      ->check(CLI::Range(0, std::numeric_limits<int>::max()))
      ->excludes(estimate_option);
  auto* camera_option = cmd->add_option(
      "--camera", o->camera,
      "also split the pelvis error along and across this camera's line of sight (a name or 1-based number of --calib)");
  cmd->add_option("--calib", o->calib, "the calibration --camera names (default: the truth folder's calib.yaml)")
      ->needs(camera_option);
  cmd->add_option("--plot", o->plot, "PNG of the error over time per joint group (default: eval.png in the estimate's folder)");
  cmd->add_flag("--json", o->json, "print one JSON object");
  cmd->callback([o] {
    MarkerSequence truth, estimate;
    nlohmann::json oracle_json;
    if (o->oracle >= 0) {
      Oracle fit = oracle(o->truth, o->oracle);
      oracle_json = {{"base_frame", o->oracle}, {"unfitted_mpjpe_mm", evaluate(fit.truth, fit.unfitted).mpjpe_mm}};
      truth = std::move(fit.truth);
      estimate = std::move(fit.fitted);
    } else if (o->estimate.empty()) {
      throw Error("eval: give --estimate or --oracle");
    } else if (o->estimate.extension() == ".bvh") {
      const std::filesystem::path truth_bvh = o->truth.extension() == ".bvh" ? o->truth : o->truth / "truth.bvh";
      const BvhFile t = read_bvh(truth_bvh), e = read_bvh(o->estimate);
      check_same_skeleton(t, e, truth_bvh.string(), o->estimate.string());
      truth = bvh_marker_sequence(t, truth_bvh.string());
      estimate = bvh_marker_sequence(e, o->estimate.string());
    } else {
      truth = read_marker_sequence(o->truth);
      estimate = read_marker_sequence(o->estimate);
    }
    const EvalResult r = evaluate(truth, estimate);
    // Before anything is written: a bad --camera leaves no plot.
    std::string ray_line;
    nlohmann::json camera_json;
    if (!o->camera.empty()) {
      const std::filesystem::path calib = !o->calib.empty() ? o->calib
                                          : is_folder(o->truth) ? o->truth / "calib.yaml"
                                                                                     : std::filesystem::path{};
      if (calib.empty()) throw Error("eval: --camera needs --calib FILE when --truth is not a synth folder");
      const std::vector<std::string> selection{o->camera};
      const Camera camera = select_cameras(read_calibration(calib), selection, calib).front();
      const RaySplit s = pelvis_ray_split(truth, estimate, camera.centre());
      camera_json = {{"name", camera.name},
                     {"pelvis_along_ray_mm", s.mean_along_mm},
                     {"pelvis_abs_along_ray_mm", s.mean_abs_along_mm},
                     {"pelvis_across_ray_mm", s.mean_across_mm},
                     {"per_frame_along_ray_mm", s.along_mm},
                     {"per_frame_across_ray_mm", s.across_mm}};
      ray_line = fmt::format("; pelvis along {}'s line of sight {:+.1f} mm (mean |.| {:.1f}), across it {:.1f} mm",
                             camera.name, s.mean_along_mm, s.mean_abs_along_mm, s.mean_across_mm);
    }

    const auto names = humaneva_marker_names();
    nlohmann::json per_joint;
    for (std::size_t m = 0; m < names.size(); ++m) per_joint[std::string(names[m])] = r.per_joint_mm[m];
    std::vector<PlotSeries> series;
    for (std::size_t g = 0; g < kGroups.size(); ++g) {
      PlotSeries s{kGroups[g].name, static_cast<int>(g), 0, {}};
      for (std::size_t k = 0; k < r.frames.size(); ++k) {
        double sum = 0;
        for (int m : kGroups[g].markers) sum += r.errors_mm[k][static_cast<std::size_t>(m)];
        s.points.emplace_back(r.frames[k], sum / static_cast<double>(kGroups[g].markers.size()));
      }
      series.push_back(std::move(s));
    }
    const std::filesystem::path plot = !o->plot.empty() ? o->plot : o->oracle >= 0 ? default_plot((is_folder(o->truth) ? o->truth : o->truth.parent_path()) / "oracle.jsonl") : default_plot(o->estimate);
    const std::filesystem::path inputs[] = {o->truth, o->estimate, o->calib};
    check_not_an_input(plot, inputs);
    write_line_plot(plot, {PlotPanel{"error per joint group", std::move(series)}}, "frame", "mm");

    nlohmann::json json{{"frames", r.frames.size()},
                        {"mpjpe_mm", r.mpjpe_mm},
                        {"pa_mpjpe_mm", r.pa_mpjpe_mm},
                        {"root_aligned_mpjpe_mm", r.root_aligned_mpjpe_mm},
                        {"pck_50mm", r.pck_50mm},
                        {"per_joint_mm", per_joint},
                        {"per_frame_mm", r.per_frame_mm},
                        {"plot", plot.string()}};
    if (o->oracle >= 0) json["oracle"] = oracle_json;
    if (!camera_json.is_null()) json["camera"] = camera_json;
    emit(o->json, json,
         fmt::format("eval: {} frames: MPJPE {:.1f} mm, root-aligned {:.1f} mm, PA-MPJPE {:.1f} mm, PCK@50mm {:.1f} %{}; plot {}\n",
                     r.frames.size(), r.mpjpe_mm, r.root_aligned_mpjpe_mm, r.pa_mpjpe_mm, 100.0 * r.pck_50mm, ray_line,
                     plot.string()));
  });
});

}  // namespace
}  // namespace hypotrack::cli
