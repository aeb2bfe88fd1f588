// hypotrack prior learn: a PCA walking prior (Sidenbladh §5.2, Crombag ch. 4) learned from BVH
// files, written as YAML for the tracker's condensation filter.
#include <fmt/format.h>

#include <iostream>
#include <memory>
#include <sstream>

#include "cli/command.hpp"
#include "hypotrack/track/motion_prior.hpp"
#include "hypotrack/util/atomic_file.hpp"
#include "hypotrack/util/error.hpp"

namespace hypotrack::cli {
namespace {

// "A:B" half-open, either side may be empty.
void parse_frames(const std::string& text, PcaLearnOptions& o) {
  const auto colon = text.find(':');
  if (colon == std::string::npos || text.find(':', colon + 1) != std::string::npos)
    throw Error(fmt::format("prior learn: --frames '{}' must be A:B", text));
  auto number = [&](const std::string& s, int fallback) {
    if (s.empty()) return fallback;
    std::size_t used = 0;
    int v = 0;
    try {
      v = std::stoi(s, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != s.size() || v < 0) throw Error(fmt::format("prior learn: --frames '{}' must be A:B with frames from 0", text));
    return v;
  };
  o.begin = number(text.substr(0, colon), 0);
  o.end = number(text.substr(colon + 1), -1);
}

void add_prior(CLI::App& app) {
  struct Options {
    std::vector<std::string> files;
    std::string out, frames;
    PcaLearnOptions learn;
    bool json = false;
  };
  auto o = std::make_shared<Options>();
  auto* prior = app.add_subcommand("prior", "Motion priors for the tracker");
  prior->require_subcommand(1);
  auto* cmd = prior->add_subcommand("learn", "Learn a PCA walking prior from BVH files of one skeleton family");
  cmd->add_option("files", o->files, "BVH files")->required();
  cmd->add_option("--out", o->out, "prior file to write (YAML)")->required();
  cmd->add_option("--rate", o->learn.rate, "frame rate to learn at, Hz (each file is subsampled to about it)")->capture_default_str();
  cmd->add_option("--variance", o->learn.variance_kept, "share of the pose variance the components keep")->capture_default_str();
  cmd->add_option("--components", o->learn.max_components, "at most this many components (0: no cap)")->capture_default_str();
  cmd->add_option("--frames", o->frames, "frames A:B (half-open) of every file (default: all)");
  cmd->add_flag("--json", o->json, "print one JSON object");
  cmd->callback([o] {
    if (!o->frames.empty()) parse_frames(o->frames, o->learn);
    const std::vector<std::filesystem::path> files(o->files.begin(), o->files.end());
    check_not_an_input(o->out, files);
    if (!o->json) std::cerr << fmt::format("prior learn: reading {} file(s)\n", files.size());
    const PcaPriorModel m = learn_pca_prior_from_bvh(files, o->learn);
    write_pca_prior(o->out, m);
    std::ostringstream text;
    text << fmt::format("{}: PCA prior, family {}, {} DOFs, {} components, {} frames at {:.3g} Hz, damping {:.3f}, residual {:.3g} deg\n",
                        o->out, m.family, m.dofs.size(), m.k(), m.training_frames, m.frame_rate, m.damping, m.residual_sigma);
    for (int k = 0; k < m.k(); ++k)
      text << fmt::format("  component {:>2}: variance {:10.3f} deg^2, step sigma {:7.3f} deg\n", k, m.variance[static_cast<std::size_t>(k)],
                          m.step_sigma[static_cast<std::size_t>(k)]);
    emit(o->json,
         {{"out", o->out},
          {"family", m.family},
          {"dofs", m.dofs},
          {"components", m.k()},
          {"variance", m.variance},
          {"step_sigma", m.step_sigma},
          {"damping", m.damping},
          {"residual_sigma", m.residual_sigma},
          {"frame_rate", m.frame_rate},
          {"training_frames", m.training_frames},
          {"sources", m.sources}},
         text.str());
  });
}

const CommandRegistrar prior_registrar(90, add_prior);

}  // namespace
}  // namespace hypotrack::cli
