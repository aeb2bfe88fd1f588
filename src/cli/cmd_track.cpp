// hypotrack track: one calibrated sequence (one or more views) tracked from a given first pose.
#include <fmt/format.h>

#include <iostream>
#include <memory>

#include "cli/command.hpp"
#include "cli/sequence_args.hpp"
#include "hypotrack/util/error.hpp"

namespace hypotrack::cli {
namespace {

struct TrackCommandOptions : SequenceArgs {
  std::string init_bvh, init, skeleton, frames, truth;
};

const CommandRegistrar track_registrar(70, [](CLI::App& app) {
  auto o = std::make_shared<TrackCommandOptions>();
  auto* cmd = app.add_subcommand("track", "Track one sequence of calibrated views, from a given first pose or one init finds");
  o->add_views_and_output(*cmd, "track output");
  cmd->add_option("--init-bvh", o->init_bvh, "first pose: FILE.bvh:FRAME");
  cmd->add_option("--init", o->init, "first pose: POSE.json (docs/tracking.md), needs --skeleton");
  cmd->add_option("--skeleton", o->skeleton, "skeleton BVH (default: the --init-bvh file's; without a first pose: init keeps its lengths)");
  cmd->add_option("--frames", o->frames, "frames A:B[:STEP], half-open");
  cmd->add_option("--truth", o->truth,
                  "diagnostics: the true motion (synth's truth.bvh); each frame's truth is scored into frames.jsonl");
  o->add_run_options(*cmd, "the summary");
  cmd->callback([o] {
    if (!o->init_bvh.empty() && !o->init.empty()) throw Error("track: give at most one of --init-bvh FILE:FRAME and --init POSE.json");
    batch::TrackJob job = o->job();
    // Neither: init finds the first pose (and, without --skeleton, the skeleton) on the first frame.
    if (!o->init_bvh.empty()) job.init = initial_pose_from_bvh(o->init_bvh, o->skeleton);
    else if (!o->init.empty()) job.init = initial_pose_from_json(o->init, o->skeleton, job.options.body);
    else job.init_skeleton = o->skeleton;
    if (!o->frames.empty()) job.frames = parse_frame_range(o->frames);
    job.truth_motion = o->truth;
    job.progress = !o->json;
    const nlohmann::json summary = batch::run_track(job);
    emit(o->json, summary,
         fmt::format("track: {} frames, {} views, {} on {}: {:.2f} frames/s, {:.0f} hypotheses/s, peak RSS {:.0f} MiB; wrote {}",
                     summary["frames"].get<int>(), summary["views"].get<int>(), job.options.optimizer,
                     summary["device"].get<std::string>(), summary["frames_per_second"].get<double>(),
                     summary["hypotheses_per_second"].get<double>(), summary["peak_rss_mib"].get<double>(), o->out));
  });
});

}  // namespace
}  // namespace hypotrack::cli
