// hypotrack profile: the likelihood along one or two DOFs around a pose, on a synthetic frame
// rendered from that pose (Roberts Figs. 5 and 7), as JSON and a PNG plot. Every sample of the
// sweep is one hypothesis of a single batch.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <memory>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <string>

#include "cli/command.hpp"
#include "hypotrack/io/bvh.hpp"
#include "hypotrack/likelihood/scorer.hpp"
#include "hypotrack/likelihood/synthetic.hpp"
#include "hypotrack/render/framing.hpp"
#include "hypotrack/util/atomic_file.hpp"
#include "hypotrack/util/error.hpp"

namespace hypotrack::cli {
namespace {

struct ProfileCommandOptions {
  std::filesystem::path bvh, config, plot, body;
  int frame = 0;
  std::string dof, dof2, groups = "0", backend = "embree";
  double range = 60.0, azimuth = 0.0;
  int steps = 41, width = 320, height = 240;
  std::uint64_t seed = 1;
  bool json = false;
};

int find_dof(const PoseSpace& space, const std::string& name) {
  for (int d = 0; d < space.size(); ++d)
    if (space.dofs[d].name == name) return d;
  std::string names;
  for (const Dof& d : space.dofs) names += (names.empty() ? "" : ", ") + d.name;
  throw Error(fmt::format("profile: no DOF '{}' in the 22-DOF pose space ({})", name, names));
}

std::vector<int> parse_groups(const std::string& text) {
  std::vector<int> out;
  std::stringstream in(text);
  for (std::string item; std::getline(in, item, ',');) {
    try {
      std::size_t used = 0;
      const int g = std::stoi(item, &used);
      if (used != item.size() || g < 0) throw std::invalid_argument(item);
      out.push_back(g);
    } catch (const std::exception&) {
      throw Error(fmt::format("--groups '{}': expected a list of group counts (0: merge by K)", text));
    }
  }
  if (out.empty()) throw Error("--groups: empty list");
  return out;
}

cv::Scalar series_colour(int i) {
  static const cv::Scalar colours[] = {{200, 80, 30}, {40, 140, 40}, {30, 30, 200}, {160, 40, 160}};
  return colours[i % 4];
}

// Lines of y (scaled to [0, 1] each) against the DOF offset, one per series.
cv::Mat line_plot(const std::vector<double>& x, const std::vector<std::vector<double>>& ys,
                  const std::vector<std::string>& labels, const std::string& title, const std::string& x_label) {
  const int W = 640, H = 400, left = 60, right = 20, top = 40, bottom = 50;
  cv::Mat img(H, W, CV_8UC3, cv::Scalar::all(255));
  const auto px = [&](double v) { return left + (v - x.front()) / (x.back() - x.front()) * (W - left - right); };
  const auto py = [&](double v) { return H - bottom - v * (H - top - bottom); };
  cv::rectangle(img, {left, top}, {W - right, H - bottom}, cv::Scalar::all(0));
  for (int t = 0; t <= 4; ++t) {
    const double v = x.front() + t * (x.back() - x.front()) / 4;
    cv::putText(img, fmt::format("{:.0f}", v), {static_cast<int>(px(v)) - 12, H - bottom + 18}, cv::FONT_HERSHEY_SIMPLEX,
                0.45, cv::Scalar::all(0));
    cv::putText(img, fmt::format("{:.2f}", t / 4.0), {8, static_cast<int>(py(t / 4.0)) + 4}, cv::FONT_HERSHEY_SIMPLEX,
                0.45, cv::Scalar::all(0));
  }
  cv::putText(img, title, {left, 25}, cv::FONT_HERSHEY_SIMPLEX, 0.55, cv::Scalar::all(0));
  cv::putText(img, x_label, {W / 2 - 80, H - 12}, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar::all(0));
  for (std::size_t s = 0; s < ys.size(); ++s) {
    const auto [lo, hi] = std::minmax_element(ys[s].begin(), ys[s].end());
    const double span = *hi - *lo > 0 ? *hi - *lo : 1.0;
    for (std::size_t i = 1; i < x.size(); ++i)
      cv::line(img, {static_cast<int>(px(x[i - 1])), static_cast<int>(py((ys[s][i - 1] - *lo) / span))},
               {static_cast<int>(px(x[i])), static_cast<int>(py((ys[s][i] - *lo) / span))}, series_colour(static_cast<int>(s)),
               2, cv::LINE_AA);
    cv::putText(img, labels[s], {W - right - 170, top + 20 + 18 * static_cast<int>(s)}, cv::FONT_HERSHEY_SIMPLEX, 0.45,
                series_colour(static_cast<int>(s)), 1, cv::LINE_AA);
  }
  return img;
}

// A heat map of values over (dof, dof2), scaled to [0, 1], with the title above.
cv::Mat heat_map(const std::vector<double>& values, int n, const std::string& title, const std::string& x_label,
                 const std::string& y_label, double range) {
  const auto [lo, hi] = std::minmax_element(values.begin(), values.end());
  cv::Mat grey(n, n, CV_8U);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i)
      grey.at<std::uint8_t>(n - 1 - j, i) =
          static_cast<std::uint8_t>(std::lround(255.0 * (values[j * n + i] - *lo) / std::max(1e-300, *hi - *lo)));
  cv::Mat big, colour;
  cv::resize(grey, big, {320, 320}, 0, 0, cv::INTER_NEAREST);
  cv::applyColorMap(big, colour, cv::COLORMAP_VIRIDIS);
  cv::Mat img(400, 380, CV_8UC3, cv::Scalar::all(255));
  colour.copyTo(img(cv::Rect(50, 40, 320, 320)));
  cv::putText(img, title, {50, 25}, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar::all(0));
  cv::putText(img, fmt::format("{} (-{:.0f}..{:.0f})", x_label, range, range), {50, 385}, cv::FONT_HERSHEY_SIMPLEX, 0.42,
              cv::Scalar::all(0));
  cv::Mat label(20, 320, CV_8UC3, cv::Scalar::all(255)), rotated;
  cv::putText(label, y_label, {5, 15}, cv::FONT_HERSHEY_SIMPLEX, 0.42, cv::Scalar::all(0));
  cv::rotate(label, rotated, cv::ROTATE_90_COUNTERCLOCKWISE);
  rotated.copyTo(img(cv::Rect(20, 40, 20, 320)));
  return img;
}

const CommandRegistrar profile_registrar(82, [](CLI::App& app) {
  auto o = std::make_shared<ProfileCommandOptions>();
  auto* cmd = app.add_subcommand("profile", "The likelihood along one or two DOFs around a pose, as JSON and a plot");
  cmd->add_option("--bvh", o->bvh, "BVH motion file (the pose and the skeleton)")->required();
  cmd->add_option("--frame", o->frame, "frame of the motion")->capture_default_str();
  cmd->add_option("--body", o->body, "body mapping file (default: the built-in mapping)");
  cmd->add_option("--dof", o->dof, "the DOF to sweep, by its pose-space name (e.g. RightElbow.hinge)")->required();
  cmd->add_option("--dof2", o->dof2, "a second DOF: a 2-D profile");
  cmd->add_option("--range", o->range, "sweep ± this many degrees (or metres) around the pose")->capture_default_str();
  cmd->add_option("--steps", o->steps, "samples per DOF (odd: the pose itself is one)")->capture_default_str();
  cmd->add_option("--groups", o->groups, "comma-separated appearance group counts, one profile each (0: merge by K)")
      ->capture_default_str();
  cmd->add_option("--config", o->config, "likelihood configuration (YAML; default data/likelihood/default.yaml values)");
  cmd->add_option("--width", o->width, "synthetic frame width")->capture_default_str();
  cmd->add_option("--height", o->height, "synthetic frame height")->capture_default_str();
  cmd->add_option("--azimuth", o->azimuth, "camera azimuth around the body, degrees")
      ->check(CLI::Range(-360.0, 360.0))
      ->capture_default_str();
  cmd->add_option("--seed", o->seed, "seed of the synthetic frame's texture and noise")->capture_default_str();
  cmd->add_option("--backend", o->backend, "embree, vulkan or auto")->capture_default_str();
  cmd->add_option("--plot", o->plot, "write the plot here (PNG)");
  cmd->add_flag("--json", o->json, "print one JSON object with every sample");
  cmd->callback([o] {
    if (o->steps < 2 || o->steps > 401) throw Error("--steps must be between 2 and 401");
    if (!(o->range > 0.0)) throw Error("--range must be > 0");
    if (o->width < 16 || o->height < 16 || o->width > 4096 || o->height > 4096)
      throw Error("profile: --width/--height must be between 16 and 4096");
    const std::vector<int> group_counts = parse_groups(o->groups);
    if (!o->plot.empty()) {
      const std::filesystem::path inputs[] = {o->bvh, o->config, o->body};
      check_not_an_input(o->plot, inputs);
    }
    const BvhFile bvh = read_bvh(o->bvh);
    if (o->frame < 0 || o->frame >= bvh.motion.frame_count)
      throw Error(fmt::format("{}: frame {} is out of range (the motion has {} frames)", o->bvh.string(), o->frame,
                              bvh.motion.frame_count));
    const BodyModel body = build_body_model(bvh.skeleton, o->body);
    const std::vector<double> pose(bvh.motion.frame(o->frame).begin(), bvh.motion.frame(o->frame).end());
    const PoseSpace space = roberts22_pose_space(body, pose);
    const int d1 = find_dof(space, o->dof), d2 = o->dof2.empty() ? -1 : find_dof(space, o->dof2);
    LikelihoodConfig config = o->config.empty() ? LikelihoodConfig{} : load_likelihood_config(o->config);
    const std::vector<Camera> views = {
        front_camera(bvh.skeleton, body, pose, o->width, o->height, 0.8, 4.0, o->azimuth * CV_PI / 180.0)};

    RendererOptions ro;
    ro.backend = o->backend;
    const auto renderer = make_renderer(ro);
    SyntheticOptions so;
    so.seed = o->seed;
    const SyntheticFrames frames = render_synthetic_frames(*renderer, bvh.skeleton, body, pose, views, so);

    // The sweep as one batch.
    const int n = o->steps, C = bvh.skeleton.channel_count, samples = d2 < 0 ? n : n * n;
    std::vector<double> base(space.size()), offsets(n), batch(static_cast<std::size_t>(samples) * C);
    space.from_frame(pose, base);
    for (int i = 0; i < n; ++i) offsets[i] = -o->range + 2.0 * o->range * i / (n - 1);
    for (int s = 0; s < samples; ++s) {
      std::vector<double> p = base;
      p[d1] += offsets[s % n];
      if (d2 >= 0) p[d2] += offsets[s / n];
      space.to_frame(p, std::span(batch).subspan(static_cast<std::size_t>(s) * C, C));
    }
    nlohmann::json runs = nlohmann::json::array();
    std::vector<std::vector<double>> dyn_series, product_series;
    std::vector<std::string> labels;
    double render_ms = 0.0, host_ms = 0.0;
    for (const int groups : group_counts) {
      LikelihoodConfig c = config;
      c.appearance.target_groups = groups;
      AppearanceModel appearance(c.appearance);
      const AppearanceSummary summary =
          appearance.initialise(*renderer, bvh.skeleton, body, pose, views, frames.observations);
      Scorer scorer(*renderer, bvh.skeleton, body, c, &space);
      scorer.set_frame(views, frames.observations, appearance);
      std::vector<double> ll(samples);
      std::vector<CueTerms> terms;
      scorer.score(batch, ll, &terms);
      render_ms += scorer.times().render_ms;
      host_ms += scorer.times().host_ms;
      std::vector<double> dyn(samples), product(samples);
      nlohmann::json rows = nlohmann::json::array();
      for (int s = 0; s < samples; ++s) {
        dyn[s] = terms[s].p_dynamic;
        product[s] = terms[s].p_dynamic * terms[s].p_background;
        nlohmann::json row = {{o->dof, offsets[s % n]},
                              {"log_likelihood", ll[s]},
                              {"p_dynamic", terms[s].p_dynamic},
                              {"p_background", terms[s].p_background}};
        if (d2 >= 0) row[o->dof2] = offsets[s / n];
        rows.push_back(row);
      }
      runs.push_back({{"groups", summary.groups}, {"target_groups", groups}, {"samples", rows}});
      dyn_series.push_back(dyn);
      product_series.push_back(product);
      labels.push_back(fmt::format("{} groups", summary.groups));
      std::cerr << fmt::format("profile: {} groups, {} hypotheses in {:.1f} ms render + {:.2f} ms host\n", summary.groups,
                               samples, scorer.times().render_ms, scorer.times().host_ms);
    }
    if (!o->plot.empty()) {
      cv::Mat plot;
      const std::string x_label = fmt::format("{} offset", o->dof);
      if (d2 < 0) {
        plot = line_plot(offsets, dyn_series, labels, "p_dynamic (scaled to [0, 1])", x_label);
      } else {
        cv::hconcat(heat_map(dyn_series[0], n, "p_dynamic", x_label, o->dof2 + " offset", o->range),
                    heat_map(product_series[0], n, "p_dynamic x p_background", x_label, o->dof2 + " offset", o->range),
                    plot);
      }
      write_image_atomic(o->plot, plot);
    }
    const nlohmann::json json = {{"bvh", o->bvh.string()},  {"frame", o->frame},     {"dof", o->dof},
                                 {"dof2", o->dof2},         {"range", o->range},     {"steps", n},
                                 {"backend", renderer->backend()}, {"width", o->width}, {"height", o->height},
                                 {"render_ms", render_ms},  {"host_ms", host_ms},
                                 {"host_overhead", render_ms > 0 ? host_ms / render_ms : 0.0}, {"runs", runs}};
    std::string text;
    for (std::size_t r = 0; r < dyn_series.size(); ++r) {
      const auto best = std::max_element(dyn_series[r].begin(), dyn_series[r].end()) - dyn_series[r].begin();
      const auto best_p = std::max_element(product_series[r].begin(), product_series[r].end()) - product_series[r].begin();
      text += fmt::format("{}: p_dynamic peaks at {} {:+.1f}", labels[r], o->dof, offsets[best % n]);
      if (d2 >= 0) text += fmt::format(", {} {:+.1f}", o->dof2, offsets[best / n]);
      text += fmt::format("; p_dynamic x p_background at {} {:+.1f}", o->dof, offsets[best_p % n]);
      if (d2 >= 0) text += fmt::format(", {} {:+.1f}", o->dof2, offsets[best_p / n]);
      text += "\n";
    }
    text += fmt::format("scoring: {:.1f} ms in the renderer, {:.2f} ms on the host ({:.2f}%)\n", render_ms, host_ms,
                        render_ms > 0 ? 100.0 * host_ms / render_ms : 0.0);
    if (!o->plot.empty()) text += fmt::format("wrote {}\n", o->plot.string());
    emit(o->json, json, text);
  });
});

}  // namespace
}  // namespace hypotrack::cli
