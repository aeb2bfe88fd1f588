// hypotrack track: one calibrated sequence (one or more views) tracked from a given first pose.
#include <fmt/format.h>

#include <iostream>
#include <memory>

#include "cli/command.hpp"
#include "hypotrack/observe/observer.hpp"
#include "hypotrack/track/track_output.hpp"
#include "hypotrack/util/error.hpp"

namespace hypotrack::cli {
namespace {

struct TrackCommandOptions {
  std::vector<std::string> videos, cameras;
  std::string calib, init_bvh, init, skeleton, out, work_size, coarse_work_size, frames, optimizer_options, truth, on_bad_frame = "stop",
              foreground_at = "work";
  TrackerOptions tracker;
  bool no_overlays = false, png = false, fit_radii_only = false, force = false;
  bool json = false;
};

const CommandRegistrar registrar(70, [](CLI::App& app) {
  auto o = std::make_shared<TrackCommandOptions>();
  auto* cmd = app.add_subcommand("track", "Track one sequence of calibrated views from a given first pose");
  cmd->add_option("--video", o->videos, "videos (or image folders), one per camera of the calibration")->required();
  cmd->add_option("--calib", o->calib, "calibration (OpenCV YAML, or Qualisys .qca.txt)")->required();
  cmd->add_option("--cameras", o->cameras,
                  "track with these cameras of the calibration only (names or 1-based numbers, e.g. cam1,cam3), "
                  "one --video each in this order (default: all)")
      ->delimiter(',');
  cmd->add_option("--init-bvh", o->init_bvh, "first pose: FILE.bvh:FRAME");
  cmd->add_option("--init", o->init, "first pose: POSE.json (docs/tracking.md), needs --skeleton");
  cmd->add_option("--skeleton", o->skeleton, "skeleton BVH (default: the --init-bvh file's)");
  cmd->add_option("--out", o->out, "output folder (must be missing or empty)")->required();
  cmd->add_flag("--force", o->force, "replace an earlier track output at --out");
  cmd->add_option("--optimizer", o->tracker.optimizer, "c2f, apf, condensation or pso")->capture_default_str();
  cmd->add_option("--optimizer-options", o->optimizer_options, "the optimiser's Options fields as a JSON object");
  cmd->add_option("--hypotheses", o->tracker.hypotheses, "particles of apf, condensation or pso");
  cmd->add_option("--prior", o->tracker.prior, "a PCA motion prior (hypotrack prior learn) instead of constant velocity");
  cmd->add_option("--work-size", o->work_size, "working size WxH (default: half the calibrated size)");
  cmd->add_option("--coarse-work-size", o->coarse_work_size,
                  "c2f: score the sampling levels and gradient search at this smaller size WxH, the CMA-ES stage at the working size");
  cmd->add_option("--foreground-at", o->foreground_at,
                  "p_f at the 'input' size, area-averaged to the working size, or at the 'work' size")
      ->capture_default_str();
  auto* threshold = cmd->add_option("--foreground-threshold", o->tracker.foreground_threshold,
                                     "background model: the Mahalanobis distance at which p_f = 1/2 (docs/observation.md; "
                                     "5.5 with --background)")
                        ->capture_default_str();
  cmd->add_option("--frames", o->frames, "frames A:B[:STEP], half-open");
  cmd->add_option("--background", o->tracker.background,
                  "the empty scene, one per --video in its order: a video, image, or image folder or pattern (not with --empty-frames)");
  cmd->add_option("--empty-frames", o->tracker.empty_frames,
                  "the videos open with N frames without the person (synth --empty-frames): the background's mean")
      ->capture_default_str();
  cmd->add_option("--backend", o->tracker.backend, "auto, vulkan or embree")->capture_default_str();
  cmd->add_option("--config", o->tracker.config, "likelihood configuration YAML (docs/likelihood.md)");
  cmd->add_option("--body", o->tracker.body,
                  "body mapping YAML: parts, radii, DOFs and limits (default: the skeleton family's built-in; docs/body_model.md)");
  cmd->add_option("--seed", o->tracker.seed, "seed of the sequence's generator")->capture_default_str();
  cmd->add_option("--root-pivot", o->tracker.root_pivot,
                  "turn the root's rotations about this fraction of the torso's axis (0: the pelvis)")
      ->capture_default_str();
  cmd->add_flag("--fit-shape", o->tracker.fit_shape,
                "fit the primitives' radii, lengths and placement to the first frame's silhouettes in all views (docs/tracking.md)");
  cmd->add_flag("--fit-shape-radii-only", o->fit_radii_only,
                "--fit-shape, but the radii only (lengths and placement as the mapping gives them)");
  cmd->add_option("--truth", o->truth,
                  "diagnostics: the true motion (synth's truth.bvh); each frame's truth is scored into frames.jsonl");
  cmd->add_flag("--search-from-truth", o->tracker.search_from_truth,
                "diagnostics, with --truth: start every frame's search from its true pose, no velocity (how far the "
                "likelihood's peak lies from the truth)");
  cmd->add_option("--on-bad-frame", o->on_bad_frame,
                  "a corrupt video frame: stop (an error, nothing written) or predict (track through it)")
      ->capture_default_str();
  cmd->add_flag("--no-overlays", o->no_overlays, "do not write overlay_cam<K>.mp4");
  cmd->add_flag("--png", o->png, "also write overlay_cam<K>/NNNNNN.png");
  cmd->add_flag("--json", o->json, "print the summary as one JSON object");
  cmd->callback([o, threshold] {
    if (!o->tracker.background.empty() && threshold->count() == 0)
      o->tracker.foreground_threshold = TrackerOptions::k_scene_foreground_threshold;
    if (o->init_bvh.empty() == o->init.empty()) throw Error("track: give exactly one of --init-bvh FILE:FRAME and --init POSE.json");
    TrackJob job;
    job.videos.assign(o->videos.begin(), o->videos.end());
    job.calib = o->calib;
    job.cameras = o->cameras;
    job.out = o->out;
    job.force = o->force;
    job.on_bad_frame = o->on_bad_frame;
    job.init = o->init.empty() ? initial_pose_from_bvh(o->init_bvh, o->skeleton) : initial_pose_from_json(o->init, o->skeleton, o->tracker.body);
    if (!o->frames.empty()) job.frames = parse_frame_range(o->frames);
    job.options = o->tracker;
    if (o->foreground_at != "input" && o->foreground_at != "work")
      throw Error(fmt::format("track: --foreground-at '{}': expected input or work", o->foreground_at));
    job.options.foreground_at_input = o->foreground_at == "input";
    if (o->fit_radii_only) {
      job.options.fit_shape = true;
      job.options.shape_fit.lengths = false;
    }
    if (!o->work_size.empty()) job.options.work_size = parse_work_size(o->work_size);
    if (!o->coarse_work_size.empty()) job.options.coarse_work_size = parse_work_size(o->coarse_work_size, "--coarse-work-size");
    if (!o->optimizer_options.empty()) {
      try {
        job.options.optimizer_options = nlohmann::json::parse(o->optimizer_options);
      } catch (const nlohmann::json::exception&) {
        throw Error(fmt::format("track: --optimizer-options '{}' is not JSON", o->optimizer_options));
      }
    }
    job.truth = o->truth;
    job.overlays = !o->no_overlays;
    job.overlay_png = o->png;
    job.progress = !o->json;
    const nlohmann::json summary = run_track(job);
    emit(o->json, summary,
         fmt::format("track: {} frames, {} views, {} on {}: {:.2f} frames/s, {:.0f} hypotheses/s, peak RSS {:.0f} MiB; wrote {}",
                     summary["frames"].get<int>(), summary["views"].get<int>(), job.options.optimizer,
                     summary["device"].get<std::string>(), summary["frames_per_second"].get<double>(),
                     summary["hypotheses_per_second"].get<double>(), summary["peak_rss_mib"].get<double>(), o->out));
  });
});

}  // namespace
}  // namespace hypotrack::cli
