// hypotrack bvh: inspect motion capture files, print posed joints, rewrite them (range, units, axes).
#include <cmath>
#include <fmt/format.h>
#include <iostream>
#include <memory>
#include <optional>
#include <string>

#include "cli/command.hpp"
#include "hypotrack/io/bvh.hpp"
#include "hypotrack/util/atomic_file.hpp"
#include "hypotrack/util/error.hpp"

namespace hypotrack::cli {
namespace {

int depth_of(const Skeleton& s, int j) {
  int d = 0;
  while (s.joints[static_cast<std::size_t>(j)].parent >= 0) {
    j = s.joints[static_cast<std::size_t>(j)].parent;
    ++d;
  }
  return d;
}

nlohmann::json info_json(const BvhFile& bvh) {
  const auto& s = bvh.skeleton;
  int end_sites = 0, depth = 0, rotation_channels = 0;
  nlohmann::json positioned = nlohmann::json::array();
  for (std::size_t j = 0; j < s.joints.size(); ++j) {
    end_sites += s.joints[j].end_site ? 1 : 0;
    depth = std::max(depth, depth_of(s, static_cast<int>(j)));
    for (auto c : s.joints[j].channels) rotation_channels += is_rotation(c) ? 1 : 0;
    if (s.has_position_channels(static_cast<int>(j))) positioned.push_back(s.joints[j].name);
  }
  return {{"joints", s.joints.size()},
          {"channels", s.channel_count},
          {"frames", bvh.motion.frame_count},
          {"frame_time", bvh.motion.frame_time},
          {"frame_rate", 1.0 / bvh.motion.frame_time},
          {"duration_s", bvh.motion.frame_count * bvh.motion.frame_time},
          {"root", s.joints.empty() ? "" : s.joints[0].name},
          {"end_sites", end_sites},
          {"max_depth", depth},
          {"rotation_channels", rotation_channels},
          {"position_channel_joints", positioned},
          {"units_scale", s.units.scale},
          {"up_axis", up_axis_name(s.units)},
          {"figure_height_m", figure_stature(s, bvh.motion.values, s.units.rotation) * s.units.scale}};
}

std::string info_text(const std::string& file, const nlohmann::json& j) {
  return fmt::format(
      "{}\n  joints {} (root {}), end sites {}, depth {}\n  channels {} per frame, {} frames at {} s ({:.3f} fps, {:.3f} s)\n"
      "  units: {} m per file unit, up axis {}; figure spans {:.3f} m\n",
      file, j["joints"].get<int>(), j["root"].get<std::string>(), j["end_sites"].get<int>(), j["max_depth"].get<int>(),
      j["channels"].get<int>(), j["frames"].get<int>(), j["frame_time"].get<double>(), j["frame_rate"].get<double>(),
      j["duration_s"].get<double>(), j["units_scale"].get<double>(), j["up_axis"].get<std::string>(),
      j["figure_height_m"].get<double>());
}

// "y", "-z", ... → (axis, negative).
std::pair<int, bool> parse_up(const std::string& text) {
  const bool negative = !text.empty() && text[0] == '-';
  const std::string axis = negative ? text.substr(1) : text;
  if (axis.size() == 1 && axis[0] >= 'x' && axis[0] <= 'z') return {axis[0] - 'x', negative};
  throw Error(fmt::format("--up '{}': expected x, y or z (optionally with '-')", text));
}

void add_info(CLI::App& parent) {
  struct Options {
    std::string file;
    bool json = false;
  };
  auto o = std::make_shared<Options>();
  auto* cmd = parent.add_subcommand("info", "Joints, channels, frames, frame time, detected units and up axis");
  cmd->add_option("file", o->file, "BVH file")->required();
  cmd->add_flag("--json", o->json, "print one JSON object");
  cmd->callback([o] {
    const auto bvh = read_bvh(o->file);
    const auto j = info_json(bvh);
    emit(o->json, j, info_text(o->file, j));
  });
}

void add_joints(CLI::App& parent) {
  struct Options {
    std::string file;
    int frame = 0;
    bool raw = false, json = false;
  };
  auto o = std::make_shared<Options>();
  auto* cmd = parent.add_subcommand("joints", "World positions of every joint in one frame (forward kinematics)");
  cmd->add_option("file", o->file, "BVH file")->required();
  cmd->add_option("--frame", o->frame, "frame index, from 0")->required();
  cmd->add_flag("--raw", o->raw, "file units and axes instead of metres, Y up");
  cmd->add_flag("--json", o->json, "print one JSON object");
  cmd->callback([o] {
    const auto bvh = read_bvh(o->file);
    const auto& s = bvh.skeleton;
    if (o->frame < 0 || o->frame >= bvh.motion.frame_count)
      fail_at(o->file, 0, fmt::format("--frame {} is outside frames 0..{}", o->frame, bvh.motion.frame_count - 1));
    std::vector<glm::dmat4> world(s.joints.size());
    if (o->raw) {
      forward_kinematics(s, bvh.motion.frame(o->frame), world);
    } else {
      forward_kinematics_metric(s, bvh.motion.frame(o->frame), world);
    }
    nlohmann::json joints = nlohmann::json::array();
    std::string text = fmt::format("{} frame {} ({})\n", o->file, o->frame, o->raw ? "file units and axes" : "metres, Y up");
    for (std::size_t j = 0; j < s.joints.size(); ++j) {
      const glm::dvec3 p(world[j][3]);
      joints.push_back({{"name", s.joints[j].name}, {"position", {p.x, p.y, p.z}}});
      text += fmt::format("  {:<32} {:12.6f} {:12.6f} {:12.6f}\n", s.joints[j].name, p.x, p.y, p.z);
    }
    const nlohmann::json out = {{"frame", o->frame},
                                {"units", o->raw ? "file" : "m"},
                                {"up_axis", o->raw ? up_axis_name(s.units) : "y"},
                                {"joints", joints}};
    emit(o->json, out, text);
  });
}

void add_convert(CLI::App& parent) {
  struct Options {
    std::string input, output, up;
    int start = 0, end = -1, step = 1, precision = 6;
    double scale = 0.0;
    bool to_metres = false, json = false;
  };
  auto o = std::make_shared<Options>();
  auto* cmd = parent.add_subcommand("convert", "Rewrite a BVH: frame range and step, unit scale, up axis");
  cmd->add_option("input", o->input, "BVH file to read")->required();
  cmd->add_option("output", o->output, "BVH file to write")->required();
  cmd->add_option("--start", o->start, "first frame (default 0)");
  cmd->add_option("--end", o->end, "last frame, inclusive (default the last)");
  cmd->add_option("--step", o->step, "keep every step-th frame; the frame time grows by step");
  auto* scale = cmd->add_option("--scale", o->scale, "multiply every length by this factor");
  auto* metres = cmd->add_flag("--to-metres", o->to_metres, "scale by the detected unit factor (file units → metres)");
  scale->excludes(metres);
  cmd->add_option("--up", o->up, "write with this up axis (x, y, z, -x, -y, -z), from the detected one");
  cmd->add_option("--precision", o->precision, "decimal places written (default 6)");
  cmd->add_flag("--json", o->json, "print one JSON object");
  cmd->callback([o, scale] {
    if (scale->count() > 0 && !(o->scale > 0.0 && std::isfinite(o->scale)))
      throw Error(fmt::format("--scale {}: must be a positive number", o->scale));
    if (o->precision < 0 || o->precision > 17) throw Error(fmt::format("--precision {}: must be 0 to 17", o->precision));
    const auto up = o->up.empty() ? std::optional<std::pair<int, bool>>() : parse_up(o->up);
    const std::filesystem::path inputs[] = {o->input};
    check_not_an_input(o->output, inputs);
    const auto in = read_bvh(o->input);
    auto out = select_frames(in, o->start, o->end < 0 ? in.motion.frame_count - 1 : o->end, o->step, o->input);
    const double factor = o->to_metres ? in.skeleton.units.scale : scale->count() > 0 ? o->scale : 1.0;
    if (factor != 1.0) scale_lengths(out, factor);
    if (up) change_axes(out, glm::transpose(up_axis_rotation(up->first, up->second)) * out.skeleton.units.rotation);
    write_bvh(o->output, out, o->precision);
    std::cerr << fmt::format("bvh convert: wrote {} frames to {}\n", out.motion.frame_count, o->output);
    const nlohmann::json j = {{"input", o->input},
                              {"output", o->output},
                              {"frames", out.motion.frame_count},
                              {"frame_time", out.motion.frame_time},
                              {"first_frame", o->start},
                              {"step", o->step},
                              {"scale", factor},
                              {"units_scale", out.skeleton.units.scale},
                              {"up_axis", up_axis_name(out.skeleton.units)}};
    emit(o->json, j,
         fmt::format("{} → {}: {} frames at {} s, lengths ×{}, up axis {}", o->input, o->output, out.motion.frame_count,
                     out.motion.frame_time, factor, up_axis_name(out.skeleton.units)));
  });
}

const CommandRegistrar bvh_registrar(20, [](CLI::App& app) {
  auto* bvh = app.add_subcommand("bvh", "Motion capture (BVH): inspect, print posed joints, convert");
  bvh->require_subcommand(1);
  add_info(*bvh);
  add_joints(*bvh);
  add_convert(*bvh);
});

}  // namespace
}  // namespace hypotrack::cli
