// hypotrack init: the person's skeleton and first pose found on one frame of calibrated views.
#include <fmt/format.h>

#include <memory>

#include "cli/command.hpp"
#include "cli/schema_options.hpp"
#include "hypotrack/batch/track_runner.hpp"
#include "hypotrack/util/error.hpp"

namespace hypotrack::cli {
namespace {

struct InitCommandOptions {
  std::vector<std::string> videos;
  std::string calib, skeleton, out;
  int frame = 0;
  bool force = false;
  std::shared_ptr<SchemaFlags> options;
  bool json = false;
};

const CommandRegistrar init_registrar(69, [](CLI::App& app) {
  auto o = std::make_shared<InitCommandOptions>();
  auto* cmd = app.add_subcommand("init", "Find the person's skeleton and first pose on one frame (what track starts from)");
  cmd->add_option("--video", o->videos, "videos (or image folders), one per camera of the calibration")->required();
  cmd->add_option("--calib", o->calib, "calibration (OpenCV YAML, or Qualisys .qca.txt)")->required();
  cmd->add_option("--out", o->out, "output folder (must be missing or empty)")->required();
  cmd->add_option("--frame", o->frame, "the video frame to start on (default 0)")->check(CLI::NonNegativeNumber);
  cmd->add_option("--skeleton", o->skeleton, "keep this skeleton's lengths and find only the pose (default: the template, scaled)");
  cmd->add_flag("--force", o->force, "replace an earlier init output at --out");
  o->options = SchemaFlags::run(*cmd);
  cmd->add_flag("--json", o->json, "print init.json as one JSON object");
  cmd->callback([o] {
    batch::TrackJob job;
    static_cast<batch::RunOptions&>(job) = batch::run_options(o->options->given());
    job.videos.assign(o->videos.begin(), o->videos.end());
    job.calib = o->calib;
    job.out = o->out;
    job.force = o->force;
    job.init_skeleton = o->skeleton;
    job.frames.start = o->frame;
    job.progress = false;
    const nlohmann::json report = batch::run_init(job);
    emit(o->json, report,
         fmt::format("init: frame {}, {} views: height {:.3f} m ({} skeleton), {:.1f} s; wrote {}", report["frame"].get<int>(),
                     report["views"].size(), report["height_m"].get<double>(), report["skeleton"].get<std::string>(),
                     report["ms"]["total"].get<double>() / 1000.0, o->out));
  });
});

}  // namespace
}  // namespace hypotrack::cli
