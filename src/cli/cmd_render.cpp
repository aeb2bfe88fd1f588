// hypotrack render: label, depth and overlay images of one pose of a motion, on any backend.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <set>
#include <string>

#include "cli/command.hpp"
#include "hypotrack/io/bvh.hpp"
#include "hypotrack/io/calibration.hpp"
#include "hypotrack/io/frames.hpp"
#include "hypotrack/model/body_model.hpp"
#include "hypotrack/render/framing.hpp"
#include "hypotrack/render/renderer.hpp"
#include "hypotrack/util/atomic_file.hpp"
#include "hypotrack/util/error.hpp"
#include "hypotrack/util/limits.hpp"

namespace hypotrack::cli {
namespace {

struct RenderCommandOptions {
  std::filesystem::path bvh, calib, out, image, body;
  int frame = 0;
  int view = 0;
  int width = 0, height = 0;   // 0: 640×480, or the --image size
  std::string backend = "embree";
  bool force = false, json = false;
};

std::vector<Camera> load_cameras(const std::filesystem::path& path) {
  const std::string ext = path.extension().string();
  if (ext == ".yaml" || ext == ".yml" || ext == ".json") return read_calibration(path);
  return import_qualisys(path);
}

// A distinct hue per part, lighter and darker cells in a checkerboard over (l, θ), caps darker.
cv::Vec3b label_colour(const BodyModel& body, std::uint32_t label) {
  if (label == kBackgroundLabel) return {0, 0, 0};
  const int part = label_part(label), region = label_region(label);
  const SurfaceGrid& grid = body.parts[static_cast<std::size_t>(part)].grid;
  const int side = grid.l_divisions * grid.theta_divisions;
  double shade = 0.45;
  if (region < side) {
    const int l = region / grid.theta_divisions, t = region % grid.theta_divisions;
    shade = ((l + t) % 2 == 0 ? 1.0 : 0.75) - 0.1 * (t % 3);
  }
  const double hue = std::fmod(part * 0.38196601125, 1.0) * 180.0;  // golden-ratio hues (OpenCV H in [0, 180))
  cv::Mat hsv(1, 1, CV_8UC3, cv::Scalar(hue, 200, 255 * shade)), bgr;
  cv::cvtColor(hsv, bgr, cv::COLOR_HSV2BGR);
  return bgr.at<cv::Vec3b>(0, 0);
}

const CommandRegistrar render_registrar(40, [](CLI::App& app) {
  auto o = std::make_shared<RenderCommandOptions>();
  auto* cmd = app.add_subcommand("render", "Render label, depth and overlay images of one pose of a motion");
  cmd->add_option("--bvh", o->bvh, "BVH motion file")->required();
  cmd->add_option("--frame", o->frame, "frame of the motion (0-based)")->capture_default_str();
  cmd->add_option("--calib", o->calib, "camera calibration (OpenCV YAML, or Qualisys .qca.txt)");
  cmd->add_option("--view", o->view, "camera of the calibration to use")->capture_default_str();
  cmd->add_option("--width", o->width, "image width without --calib (default 640, or the --image width)");
  cmd->add_option("--height", o->height, "image height without --calib (default 480, or the --image height)");
  cmd->add_option("--body", o->body, "body mapping file (default: the built-in mapping of the skeleton's family)");
  cmd->add_option("--backend", o->backend, "embree, naive, vulkan or auto")->capture_default_str();
  cmd->add_option("--out", o->out, "output folder for labels.png, depth.png (and overlay.png); must be missing or empty")->required();
  cmd->add_flag("--force", o->force, "replace an earlier render output at --out");
  cmd->add_option("--image", o->image, "a frame to draw the model over (overlay.png)");
  cmd->add_flag("--json", o->json, "print one JSON object");
  cmd->callback([o] {
    OutputFolder folder(o->out, "render", o->force);
    const BvhFile bvh = read_bvh(o->bvh);
    if (o->frame < 0 || o->frame >= bvh.motion.frame_count)
      throw Error(fmt::format("{}: frame {} is out of range (the motion has {} frames)", o->bvh.string(), o->frame,
                              bvh.motion.frame_count));
    const BodyModel body = build_body_model(bvh.skeleton, o->body);
    const auto frame = bvh.motion.frame(o->frame);

    cv::Mat image;
    if (!o->image.empty()) {
      image = read_image(o->image, cv::IMREAD_COLOR);
      if (image.empty()) throw Error(fmt::format("{}: cannot read the image", o->image.string()));
    }
    Camera camera;
    if (!o->calib.empty()) {
      if (o->width != 0 || o->height != 0) throw Error("render: --width/--height conflict with --calib");
      const std::vector<Camera> cameras = load_cameras(o->calib);
      if (o->view < 0 || o->view >= static_cast<int>(cameras.size()))
        throw Error(fmt::format("{}: no view {} (the calibration has {} cameras)", o->calib.string(), o->view,
                                cameras.size()));
      camera = cameras[static_cast<std::size_t>(o->view)];
      if (!image.empty()) fit_to_video(camera, image.cols, image.rows, o->image.string());
    } else {
      const int width = o->width != 0 ? o->width : (image.empty() ? 640 : image.cols);
      const int height = o->height != 0 ? o->height : (image.empty() ? 480 : image.rows);
      if (width <= 0 || height <= 0 || width > kMaxImageSide || height > kMaxImageSide)
        throw Error(fmt::format("render: image size {}x{} must be between 1 and {} per side", width, height, kMaxImageSide));
      camera = front_camera(bvh.skeleton, body, frame, width, height);
    }
    if (!image.empty() && (image.cols != camera.width || image.rows != camera.height))
      cv::resize(image, image, cv::Size(camera.width, camera.height), 0, 0, cv::INTER_AREA);

    RendererOptions options;
    options.backend = o->backend;
    const auto renderer = make_renderer(options);
    BatchRequest request;
    request.skeleton = &bvh.skeleton;
    request.body = &body;
    request.hypotheses = 1;
    request.poses = frame;
    request.views = std::span<const Camera>(&camera, 1);
    request.outputs.labels = true;
    request.outputs.depth = true;
    std::cerr << fmt::format("render: {} frame {} at {}x{} on {}\n", o->bvh.string(), o->frame, camera.width,
                             camera.height, renderer->device());
    BatchResult result;
    renderer->render(request, result);

    const int W = camera.width, H = camera.height;
    cv::Mat labels(H, W, CV_8UC3), depth(H, W, CV_16U);
    std::set<int> parts;
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x) {
        const std::size_t p = static_cast<std::size_t>(y) * W + x;
        const std::uint32_t label = result.labels[p];
        labels.at<cv::Vec3b>(y, x) = label_colour(body, label);
        depth.at<std::uint16_t>(y, x) =
            static_cast<std::uint16_t>(std::clamp(std::lround(result.depth[p] * 1000.0), 0L, 65535L));
        if (label != kBackgroundLabel) parts.insert(label_part(label));
      }
    cv::Mat overlay;
    if (!image.empty()) {
      overlay = image.clone();
      for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x)
          if (result.labels[static_cast<std::size_t>(y) * W + x] != kBackgroundLabel) {
            const cv::Vec3b a = image.at<cv::Vec3b>(y, x), b = labels.at<cv::Vec3b>(y, x);
            for (int c = 0; c < 3; ++c) overlay.at<cv::Vec3b>(y, x)[c] = static_cast<std::uint8_t>((a[c] + 2 * b[c]) / 3);
          }
    }
    // The two or three images appear together or not at all.
    std::vector<std::pair<std::filesystem::path, cv::Mat>> images = {{folder.path() / "labels.png", labels},
                                                                      {folder.path() / "depth.png", depth}};
    if (!overlay.empty()) images.emplace_back(folder.path() / "overlay.png", overlay);
    write_images_atomic(images);
    folder.commit();

    const std::uint32_t model_pixels = result.silhouettes[0].model_pixels;
    if (model_pixels == 0) std::cerr << "render: warning: the body is not in view of this camera\n";
    nlohmann::json json = {{"backend", result.backend},   {"width", W},
                           {"height", H},                 {"model_pixels", model_pixels},
                           {"parts_visible", parts.size()}, {"out", o->out.string()}};
    emit(o->json, json,
         fmt::format("render: {} — {} model pixels, {} of {} parts visible; wrote {}", result.backend, model_pixels,
                     parts.size(), body.parts.size(), o->out.string()));
  });
});

}  // namespace
}  // namespace hypotrack::cli
