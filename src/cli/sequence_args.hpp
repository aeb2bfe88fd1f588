#pragma once
// What `track` and `init` both take: the calibrated views, the output folder and every option of
// a run (the schema's flags), turned into the runner's TrackJob in one place.
#include <CLI/CLI.hpp>
#include <memory>
#include <string>
#include <vector>

#include "cli/schema_options.hpp"
#include "hypotrack/batch/track_runner.hpp"

namespace hypotrack::cli {

struct SequenceArgs {
  std::vector<std::string> videos;
  std::string calib, out;
  bool force = false;
  std::shared_ptr<SchemaFlags> options;
  bool json = false;

  // --video, --calib, --out and --force (`what`: the command's output, for --force's help).
  void add_views_and_output(CLI::App& cmd, const std::string& what) {
    cmd.add_option("--video", videos, "videos (or image folders), one per camera of the calibration")->required();
    cmd.add_option("--calib", calib, "calibration (OpenCV YAML, or Qualisys .qca.txt)")->required();
    cmd.add_option("--out", out, "output folder (must be missing or empty)")->required();
    cmd.add_flag("--force", force, "replace an earlier " + what + " at --out");
  }
  // Every option of the schema, then --json (`what`: what it prints).
  void add_run_options(CLI::App& cmd, const std::string& what) {
    options = SchemaFlags::run(cmd);
    cmd.add_flag("--json", json, "print " + what + " as one JSON object");
  }
  batch::TrackJob job() const {
    batch::TrackJob job;
    static_cast<batch::RunOptions&>(job) = batch::run_options(options->given());
    job.videos.assign(videos.begin(), videos.end());
    job.calib = calib;
    job.out = out;
    job.force = force;
    return job;
  }
};

}  // namespace hypotrack::cli
