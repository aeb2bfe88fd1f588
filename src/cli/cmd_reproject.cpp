// hypotrack reproject: a track's model keypoints projected into a camera against that camera's
// 2D keypoint detections, as % of the person's image height: the accuracy figure of a real clip
// without ground truth, most telling for a camera the track did not use (leave-one-camera-out).
#include <fmt/format.h>

#include <memory>

#include "cli/command.hpp"
#include "hypotrack/eval/reproject.hpp"
#include "hypotrack/keypoints/keypoints.hpp"

namespace hypotrack::cli {
namespace {

struct ReprojectCommandOptions {
  std::filesystem::path track, keypoints, calib;
  std::vector<std::string> cameras;
  double min_confidence = 0.3;
  bool json = false;
};

nlohmann::json stats_json(const KeypointErrorStats& s) {
  return {{"count", s.count}, {"median_pct", s.median_pct}, {"p90_pct", s.p90_pct}};
}

const CommandRegistrar reproject_registrar(86, [](CLI::App& app) {
  auto o = std::make_shared<ReprojectCommandOptions>();
  auto* cmd = app.add_subcommand("reproject",
                                 "A track's model keypoints projected into cameras against their 2D keypoints: error as % of the "
                                 "person's image height");
  cmd->add_option("--track", o->track, "hypotrack track output folder (motion.bvh, frames.jsonl, summary.json)")->required();
  cmd->add_option("--keypoints", o->keypoints,
                  "2D keypoints, one folder per camera of --calib (cam<K>/, Pose2Sim's pose/*_json/, OpenPose --write_json folders)")
      ->required();
  cmd->add_option("--calib", o->calib, "the calibration (OpenCV YAML, or Qualisys .qca.txt)")->required();
  cmd->add_option("--camera", o->cameras, "a camera to project into: name or 1-based number (repeatable; default: every camera)");
  cmd->add_option("--min-confidence", o->min_confidence, "detections below this confidence are not compared")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  cmd->add_flag("--json", o->json, "print one JSON object");
  cmd->callback([o] {
    const ReprojectReport r = reproject_keypoints(o->track, o->keypoints, o->calib, o->cameras, o->min_confidence);
    const auto names = coco_keypoint_names();
    std::string text = fmt::format(
        "reproject: error as % of the person's image height (head top to lower ankle), detections of confidence >= {}\n",
        r.min_confidence);
    nlohmann::json cameras = nlohmann::json::array();
    for (const CameraReprojection& c : r.cameras) {
      text += fmt::format("cam{} '{}': {} frames\n  {:<16} {:>6} {:>9} {:>7}\n", c.view, c.name, c.frames, "keypoint", "count",
                          "median %", "p90 %");
      nlohmann::json per_keypoint;
      for (std::size_t k = 0; k < c.keypoints.size(); ++k) {
        const KeypointErrorStats& s = c.keypoints[k];
        text += s.count == 0 ? fmt::format("  {:<16} {:>6} {:>9} {:>7}\n", names[k], 0, "-", "-")
                             : fmt::format("  {:<16} {:>6} {:>9.2f} {:>7.2f}\n", names[k], s.count, s.median_pct, s.p90_pct);
        per_keypoint[std::string(names[k])] = stats_json(s);
      }
      text += fmt::format("  {:<16} {:>6} {:>9.2f} {:>7.2f}\n", "all", c.all.count, c.all.median_pct, c.all.p90_pct);
      nlohmann::json cj = stats_json(c.all);
      cj.update({{"name", c.name}, {"view", c.view}, {"frames", c.frames}, {"keypoints", per_keypoint}});
      cameras.push_back(std::move(cj));
    }
    text += fmt::format("all cameras: median {:.2f} %, p90 {:.2f} % over {} keypoints", r.all.median_pct, r.all.p90_pct,
                        r.all.count);
    nlohmann::json json = stats_json(r.all);
    json.update({{"min_confidence", r.min_confidence}, {"cameras", cameras}});
    emit(o->json, json, text);
  });
});

}  // namespace
}  // namespace hypotrack::cli
