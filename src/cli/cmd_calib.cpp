// hypotrack calib: import a Qualisys calibration into hypotrack's OpenCV YAML, and inspect one.
#include <fmt/format.h>
#include <iostream>
#include <string>

#include "cli/command.hpp"
#include "hypotrack/io/calibration.hpp"
#include "hypotrack/io/frames.hpp"
#include "hypotrack/util/atomic_file.hpp"
#include "hypotrack/util/error.hpp"

namespace hypotrack::cli {
namespace {

// Figures as they stand in the file: the principal point in OpenCV's convention.
nlohmann::json describe(const Camera& c) {
  const cv::Matx33d k = opencv_camera_matrix(c);
  const glm::dvec3 centre = c.centre();  // for orthographic cameras: the origin of their z = 0 plane
  return {{"name", c.name},           {"width", c.width},       {"height", c.height},
          {"orthographic", c.orthographic}, {"fx", c.fx},       {"fy", c.fy},
          {"cx", k(0, 2)},            {"cy", k(1, 2)},          {"distortion", c.distortion},
          {"centre", {centre.x, centre.y, centre.z}}};
}

std::string describe_text(const std::vector<Camera>& cameras) {
  std::string text = fmt::format("{} camera{}\n", cameras.size(), cameras.size() == 1 ? "" : "s");
  for (const auto& c : cameras) {
    const auto j = describe(c);
    text += fmt::format("  {:<10} {}x{} {} fx {:.2f} fy {:.2f} cx {:.2f} cy {:.2f} at ({:.3f}, {:.3f}, {:.3f}) m\n", c.name,
                        c.width, c.height, c.orthographic ? "orthographic" : "pinhole", c.fx, c.fy, j["cx"].get<double>(),
                        j["cy"].get<double>(), j["centre"][0].get<double>(), j["centre"][1].get<double>(),
                        j["centre"][2].get<double>());
  }
  return text;
}

nlohmann::json summary(const std::vector<Camera>& cameras) {
  nlohmann::json views = nlohmann::json::array();
  for (const auto& c : cameras) views.push_back(describe(c));
  return {{"cameras", cameras.size()}, {"views", views}};
}

// The video of each camera in `dir` is <name>.<extension>; the calibration takes its frame size.
void fit_videos(std::vector<Camera>& cameras, const std::filesystem::path& dir) {
  for (auto& c : cameras) {
    std::filesystem::path found;
    for (const char* ext : {".mp4", ".avi", ".mov", ".mkv", ".webm"})
      if (std::error_code ec; std::filesystem::is_regular_file(dir / (c.name + ext), ec)) {
        found = dir / (c.name + ext);
        break;
      }
    if (found.empty()) fail_at(dir, 0, fmt::format("no video for camera '{}' (looked for {}.mp4/.avi/.mov/.mkv/.webm)", c.name, c.name));
    const VideoInfo info = probe_video(found);
    if (info.width != c.width || info.height != c.height)
      std::cerr << fmt::format("calib: {} is {}x{}; camera '{}' calibrated for {}x{} keeps K and takes the video's size\n",
                               found.string(), info.width, info.height, c.name, c.width, c.height);
    fit_to_video(c, info.width, info.height, found.string());
  }
}

const CommandRegistrar calib_registrar(30, [](CLI::App& app) {
  auto* calib = app.add_subcommand("calib", "Camera calibrations: import and inspect");
  calib->require_subcommand(1);

  struct ImportOptions {
    std::string input, output, videos;
    bool json = false;
  };
  auto import_options = std::make_shared<ImportOptions>();
  auto* import = calib->add_subcommand("import", "Convert a Qualisys .qca(.txt) calibration to hypotrack's OpenCV YAML");
  import->add_option("input", import_options->input, "Qualisys calibration XML")->required();
  import->add_option("output", import_options->output, "output .yaml (OpenCV FileStorage)")->required();
  import->add_option("--videos", import_options->videos,
                     "folder with each camera's video <name>.mp4: image sizes follow the videos");
  import->add_flag("--json", import_options->json, "print one JSON object");
  import->callback([import_options] {
    const auto& o = *import_options;
    const std::filesystem::path inputs[] = {o.input};
    check_not_an_input(o.output, inputs);
    auto cameras = import_qualisys(o.input);
    if (!o.videos.empty()) fit_videos(cameras, o.videos);
    write_calibration(o.output, cameras);
    std::cerr << fmt::format("calib: wrote {} cameras to {}\n", cameras.size(), o.output);
    auto json = summary(cameras);
    json["output"] = o.output;
    emit(o.json, json, describe_text(cameras));
  });

  struct InfoOptions {
    std::string file;
    bool json = false;
  };
  auto info_options = std::make_shared<InfoOptions>();
  auto* info = calib->add_subcommand("info", "List the cameras of a calibration file");
  info->add_option("file", info_options->file, "calibration .yaml")->required();
  info->add_flag("--json", info_options->json, "print one JSON object");
  info->callback([info_options] {
    const auto cameras = read_calibration(info_options->file);
    auto json = summary(cameras);
    json["file"] = info_options->file;
    emit(info_options->json, json, describe_text(cameras));
  });
});

}  // namespace
}  // namespace hypotrack::cli
