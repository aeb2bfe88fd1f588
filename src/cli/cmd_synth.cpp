// hypotrack synth: calibrated multi-view video of a real skinned human mesh driven by motion
// capture, with its ground truth (docs/synth.md).
#include <unistd.h>

#include <fmt/format.h>

#include <iostream>
#include <memory>
#include <string>

#include "cli/command.hpp"
#include "hypotrack/observe/observer.hpp"
#include "hypotrack/synth/synth.hpp"
#include "hypotrack/util/error.hpp"

namespace hypotrack::cli {
namespace {

struct SynthCommandOptions {
  SynthOptions synth;
  std::string size = "640x480";
  bool json = false;
};

const CommandRegistrar synth_registrar(68, [](CLI::App& app) {
  auto o = std::make_shared<SynthCommandOptions>();
  SynthOptions& so = o->synth;
  auto* cmd = app.add_subcommand("synth", "Render synthetic multi-view video of a skinned human mesh from a BVH, with ground truth");
  cmd->add_option("--bvh", so.bvh, "BVH motion (any of the four skeleton families)")->required();
  cmd->add_option("--frames", so.frames, "A:B[:STEP], half-open like a Python slice")->capture_default_str();
  cmd->add_option("--cameras", so.cameras, "number of views placed around the subject")->capture_default_str();
  cmd->add_option("--calib", so.calib, "use the views of this calibration (OpenCV YAML or Qualisys .qca.txt) instead");
  cmd->add_option("--size", o->size, "WxH of placed views, 16 to 8191 each way (the MP4 encoder's limit)")->capture_default_str();
  cmd->add_option("--background", so.background, "#rrggbb, or a video or image file")->capture_default_str();
  cmd->add_option("--out", so.out, "output folder (must be missing or empty)")->required();
  cmd->add_flag("--force", so.force, "replace an earlier synth output at --out");
  cmd->add_option("--seed", so.seed, "seed for body shape, clothing and noise")->capture_default_str();
  cmd->add_option("--noise", so.noise, "sensor noise sigma, 8-bit grey levels")->capture_default_str();
  cmd->add_flag("--blur", so.blur, "motion blur from sub-frame samples");
  cmd->add_option("--jpeg", so.jpeg_quality, "JPEG quality 1..100 each frame goes through before the MP4 (0: none)")->capture_default_str();
  cmd->add_option("--empty-frames", so.empty_frames, "leading frames without the person")->capture_default_str();
  cmd->add_option("--shape", so.shape, "morph target weights, e.g. caucasian-female-young=0.8 (default: chosen by seed)");
  cmd->add_flag("--png", so.png, "also write cam<K>/NNNNNN.png");
  cmd->add_flag("--json", o->json, "print one JSON object");
  cmd->callback([o] {
    SynthOptions& s = o->synth;
    const cv::Size size = parse_work_size(o->size, "synth: --size");
    s.width = size.width;
    s.height = size.height;
    // One line rewritten in place on a terminal; elsewhere (a log, a pipe) whole lines, so that an
    // error ends stderr on a line of its own.
    const bool tty = ::isatty(STDERR_FILENO) != 0;
    const SynthSummary r = run_synth(s, [tty](int done, int total) {
      if (done % 25 == 0 || done == total) std::cerr << fmt::format("synth: frame {}/{}{}", done, total, tty ? '\r' : '\n') << std::flush;
    });
    if (tty) std::cerr << '\n';
    const nlohmann::json json{{"out", s.out.string()},     {"family", r.family},   {"frames", r.frames},
                              {"cameras", r.cameras},      {"width", r.width},     {"height", r.height},
                              {"fps_video", r.fps_video},  {"seconds", r.seconds}, {"frames_per_second", r.frames_per_second},
                              {"codec", r.codec}};
    emit(o->json, json,
         fmt::format("synth: {} frames x {} views of {}x{} ({}) in {} at {:.1f} frames/s\n", r.frames, r.cameras, r.width,
                     r.height, r.family, s.out.string(), r.frames_per_second));
  });
});

}  // namespace
}  // namespace hypotrack::cli
