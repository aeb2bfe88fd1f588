// hypotrack init: the person's skeleton and first pose found on one frame of calibrated views.
#include <fmt/format.h>

#include <memory>

#include "cli/command.hpp"
#include "cli/sequence_args.hpp"
#include "hypotrack/util/error.hpp"

namespace hypotrack::cli {
namespace {

struct InitCommandOptions : SequenceArgs {
  std::string skeleton;
  int frame = 0;
};

const CommandRegistrar init_registrar(69, [](CLI::App& app) {
  auto o = std::make_shared<InitCommandOptions>();
  auto* cmd = app.add_subcommand("init", "Find the person's skeleton and first pose on one frame (what track starts from)");
  o->add_views_and_output(*cmd, "init output");
  cmd->add_option("--frame", o->frame, "the video frame to start on (default 0)")->check(CLI::NonNegativeNumber);
  cmd->add_option("--skeleton", o->skeleton, "keep this skeleton's lengths and find only the pose (default: the template, scaled)");
  o->add_run_options(*cmd, "init.json");
  cmd->callback([o] {
    batch::TrackJob job = o->job();
    job.init_skeleton = o->skeleton;
    job.frames.start = o->frame;
    job.progress = false;
    const nlohmann::json report = batch::run_init(job);
    emit(o->json, report,
         fmt::format("init: frame {}, {} views, from the {}: height {:.3f} m ({} skeleton), {:.1f} s; wrote {}",
                     report["frame"].get<int>(), report["views"].size(), report["method"].get<std::string>(),
                     report["height_m"].get<double>(), report["skeleton"].get<std::string>(),
                     report["ms"]["total"].get<double>() / 1000.0, o->out));
  });
});

}  // namespace
}  // namespace hypotrack::cli
