// hypotrack silhouette-iou: a tracked model's silhouette against an independent foreground (MOG2
// or a temporal median), per view and frame: the accuracy figure of clips without ground truth.
#include <fmt/format.h>

#include <iostream>
#include <memory>
#include <optional>

#include "cli/command.hpp"
#include "hypotrack/eval/silhouette_iou.hpp"
#include "hypotrack/observe/observer.hpp"
#include "hypotrack/util/atomic_file.hpp"
#include "hypotrack/util/error.hpp"
#include "hypotrack/util/temp_folder.hpp"

namespace hypotrack::cli {
namespace {

struct SilhouetteIouCommandOptions {
  std::filesystem::path track, calib, body, pictures;
  std::vector<std::string> videos;
  std::string work_size;
  SilhouetteIouOptions iou;
  double threshold = 0.7;
  bool all_foreground = false, force = false;
  bool json = false;
};

const CommandRegistrar silhouette_iou_registrar(85, [](CLI::App& app) {
  auto o = std::make_shared<SilhouetteIouCommandOptions>();
  auto* cmd = app.add_subcommand("silhouette-iou",
                                 "IoU of a tracked model's silhouette with an independent foreground (MOG2 or temporal median)");
  cmd->add_option("--track", o->track, "hypotrack track output folder (motion.bvh, frames.jsonl)")->required();
  cmd->add_option("--video", o->videos, "the videos that were tracked, one per camera")->required();
  cmd->add_option("--calib", o->calib, "their calibration (OpenCV YAML, or Qualisys .qca.txt)")->required();
  cmd->add_option("--body", o->body, "body mapping file (default: the track's, from its summary.json, else the skeleton family's built-in)");
  cmd->add_option("--method", o->iou.method, "median or mog2")->capture_default_str();
  cmd->add_option("--work-size", o->work_size, "size compared at, WxH (default: a quarter of the calibrated size)");
  cmd->add_option("--median-frames", o->iou.median_frames, "median: frames spread over the clip")->capture_default_str();
  cmd->add_option("--median-threshold", o->iou.median_threshold, "median: largest channel difference that is background")
      ->capture_default_str();
  cmd->add_option("--mog2-history", o->iou.mog2_history, "mog2: history")->capture_default_str();
  cmd->add_option("--mog2-var-threshold", o->iou.mog2_var_threshold, "mog2: varThreshold")->capture_default_str();
  cmd->add_option("--open", o->iou.open_px, "opening of the foreground, pixels (0: none)")->capture_default_str();
  cmd->add_flag("--all-foreground", o->all_foreground, "count every foreground component (default: those touching the model)");
  cmd->add_option("--threshold", o->threshold, "IoU target: pairs below it are counted")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  cmd->add_option("--pictures", o->pictures, "write comparison pictures DIR/cam<K>/NNNNNN.png (DIR missing or empty)");
  cmd->add_flag("--force", o->force, "replace earlier silhouette-iou pictures at --pictures");
  cmd->add_flag("--json", o->json, "print one JSON object");
  cmd->callback([o] {
    if (!o->work_size.empty()) o->iou.work_size = parse_work_size(o->work_size);
    o->iou.keep_touching = !o->all_foreground;
    // Pictures go to a temporary folder moved into place at the end, so a failed run leaves none.
    std::optional<OutputFolder> pictures;
    if (!o->pictures.empty()) pictures.emplace(o->pictures, "silhouette-iou", o->force);
    const SilhouetteIouReport r = evaluate_silhouette_iou(o->track, {o->videos.begin(), o->videos.end()}, o->calib, o->body,
                                                          o->iou, o->threshold, pictures ? pictures->path() : std::filesystem::path{});
    if (pictures) pictures->commit();

    nlohmann::json views = nlohmann::json::array();
    std::string text = fmt::format("silhouette-iou ({}, {}x{}): {} frames, body {}{}\n", o->iou.method, r.work_size.width,
                                   r.work_size.height, r.frames.size(), r.body, r.fitted_shape ? " with the fitted shape" : "");
    for (std::size_t v = 0; v < r.views.size(); ++v) {
      const auto worst = std::min_element(r.iou[v].begin(), r.iou[v].end()) - r.iou[v].begin();
      views.push_back({{"name", r.views[v]}, {"min", r.min[v]}, {"mean", r.mean[v]},
                       {"worst_frame", r.frames[static_cast<std::size_t>(worst)]}, {"iou", r.iou[v]}});
      text += fmt::format("  cam{} {:<8} min {:.3f} (frame {}) mean {:.3f}\n", v + 1, r.views[v], r.min[v],
                          r.frames[static_cast<std::size_t>(worst)], r.mean[v]);
    }
    text += fmt::format("  all views: min {:.3f}, mean {:.3f}; {} of {} view-frames below {}", r.overall_min,
                        r.overall_mean, r.below_threshold, r.frames.size() * r.views.size(), r.threshold);
    const nlohmann::json json{{"method", o->iou.method},
                              {"work_size", {r.work_size.width, r.work_size.height}},
                              {"body", r.body},
                              {"fitted_shape", r.fitted_shape},
                              {"frames", r.frames},
                              {"views", views},
                              {"min", r.overall_min},
                              {"mean", r.overall_mean},
                              {"threshold", r.threshold},
                              {"below_threshold", r.below_threshold},
                              {"pictures", o->pictures.string()}};
    emit(o->json, json, text);
  });
});

}  // namespace
}  // namespace hypotrack::cli
