// hypotrack body: the body model a BVH skeleton gets (built-in family, automatic mapping or a
// mapping file), and the 15 HumanEva markers of one frame; or the default mapping's text.
#include <fmt/format.h>

#include <memory>
#include <string>

#include "cli/command.hpp"
#include "hypotrack/io/bvh.hpp"
#include "hypotrack/model/auto_mapping.hpp"
#include "hypotrack/model/body_model.hpp"
#include "hypotrack/util/error.hpp"

namespace hypotrack::cli {
namespace {

std::string_view kind_name(PrimitiveKind k) {
  switch (k) {
    case PrimitiveKind::Cone: return "cone";
    case PrimitiveKind::Ellipsoid: return "ellipsoid";
    case PrimitiveKind::Box: return "box";
  }
  return "?";
}

void add_body(CLI::App& app) {
  struct Options {
    std::string file, mapping;
    int frame = 0;
    bool json = false, print_mapping = false;
  };
  auto o = std::make_shared<Options>();
  auto* cmd = app.add_subcommand("body", "The body model of a BVH skeleton: parts, primitives, regions, HumanEva markers");
  cmd->add_option("file", o->file, "BVH file")->required();
  cmd->add_option("--frame", o->frame, "frame for the markers, from 0 (default 0)");
  auto* mapping = cmd->add_option("--mapping", o->mapping,
                                  "body mapping file (YAML or JSON, docs/body_model.md); default: the built-in one, else the automatic one");
  cmd->add_flag("--json", o->json, "print one JSON object");
  cmd->add_flag("--print-mapping", o->print_mapping,
                "print the mapping text the default body is built from (the built-in file or the automatic mapping), to save and edit")
      ->excludes(mapping);
  cmd->callback([o] {
    const BvhFile bvh = read_bvh(o->file);
    if (o->frame < 0 || o->frame >= bvh.motion.frame_count)
      fail_at(o->file, 0, fmt::format("--frame {} is outside frames 0..{}", o->frame, bvh.motion.frame_count - 1));
    const Skeleton& s = bvh.skeleton;
    if (o->print_mapping) {
      const std::string text = body_mapping_text(s);
      build_body_model(s);   // it parses
      fmt::print("{}", text);
      return;
    }
    const BodyModel body = build_body_model(s, o->mapping);
    const std::string source = !o->mapping.empty() ? o->mapping : body.family == kAutoFamily ? "automatic" : "built-in";
    const auto markers = humaneva_markers(s, body, bvh.motion.frame(o->frame));

    nlohmann::json parts = nlohmann::json::array();
    std::string text = fmt::format("{}: family {}, mapping {}\n  {:<16} {:<22} {:<9} {:>15} {:>6} {:>7} {:>7}\n", o->file,
                                   body.family, source, "part", "bone", "kind",
                                   "radius0 (m)", "taper", "length", "regions");
    for (std::size_t p = 0; p < body.parts.size(); ++p) {
      const Part& part = body.parts[p];
      const Primitive& prim = part.primitive;
      const std::string& bone = s.joints.at(static_cast<std::size_t>(part.bone)).name;
      parts.push_back({{"name", part.name},
                       {"bone", bone},
                       {"kind", kind_name(prim.kind)},
                       {"radius0", {prim.radius0.x, prim.radius0.y}},
                       {"taper", prim.taper},
                       {"length", prim.length},
                       {"l_divisions", part.grid.l_divisions},
                       {"theta_divisions", part.grid.theta_divisions},
                       {"regions", region_count(part)},
                       {"label_base", make_label(static_cast<int>(p), 0)}});
      text += fmt::format("  {:<16} {:<22} {:<9} {:>7.3f} {:>7.3f} {:>6.2f} {:>7.3f} {:>7}\n", part.name, bone,
                          kind_name(prim.kind), prim.radius0.x, prim.radius0.y, prim.taper, prim.length, region_count(part));
    }
    text += fmt::format("  {} atomic regions\nHumanEva markers, frame {} (metres, Y up):\n", body.atomic_region_count(), o->frame);
    nlohmann::json marks = nlohmann::json::array();
    for (std::size_t m = 0; m < markers.size(); ++m) {
      const auto& x = markers[m];
      marks.push_back({{"name", humaneva_marker_names()[m]}, {"position", {x.x, x.y, x.z}}});
      text += fmt::format("  {:<16} {:>8.4f} {:>8.4f} {:>8.4f}\n", humaneva_marker_names()[m], x.x, x.y, x.z);
    }
    emit(o->json,
         {{"file", o->file},
          {"family", body.family},
          {"mapping", source},
          {"frame", o->frame},
          {"parts", parts},
          {"atomic_regions", body.atomic_region_count()},
          {"roberts22_dofs", body.roberts22.size()},
          {"markers", marks}},
         text);
  });
}

const CommandRegistrar body_registrar(25, add_body);

}  // namespace
}  // namespace hypotrack::cli
