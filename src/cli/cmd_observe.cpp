// hypotrack observe: the observation stage alone (undistort, working size, colour bins,
// background model and foreground, edges), per frame images and a summary with the time per stage.
// With --appearance TRUTH.bvh it also runs Roberts' appearance model from the true pose of every
// frame (initialised in the first, eq. 12 after) and reports the number of groups over time (Fig. 8).
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <iostream>
#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/video/background_segm.hpp>
#include <string>

#include "cli/command.hpp"
#include "cli/plot.hpp"
#include "hypotrack/io/bvh.hpp"
#include "hypotrack/io/calibration.hpp"
#include "hypotrack/io/frames.hpp"
#include "hypotrack/likelihood/appearance.hpp"
#include "hypotrack/observe/observer.hpp"
#include "hypotrack/util/atomic_file.hpp"
#include "hypotrack/util/error.hpp"
#include "hypotrack/util/temp_folder.hpp"
#include "hypotrack/util/limits.hpp"
#include "hypotrack/util/text_file.hpp"

namespace hypotrack::cli {
namespace {

struct ObserveCommandOptions {
  std::filesystem::path video, calib, out, appearance, groups_plot, masks;
  int view = 0;
  std::string frames, work_size, init = "median", edges = "canny", foreground_at = "work";
  int init_frames = 30, appearance_start = 0;
  double learning_rate = BackgroundOptions{}.learning_rate;
  double threshold = BackgroundOptions{}.threshold;
  bool shadow_robust = false, moving_edges = false, mog2 = false, force = false, json = false;
};

Camera video_camera(const ObserveCommandOptions& o, const VideoInfo& info) {
  if (o.calib.empty()) {
    // No calibration: an ideal camera of the video's size (nothing to undistort).
    Camera c;
    c.name = "video";
    c.width = info.width;
    c.height = info.height;
    c.fx = c.fy = info.width;
    c.cx = 0.5 * info.width;
    c.cy = 0.5 * info.height;
    return c;
  }
  const std::string ext = o.calib.extension().string();
  const std::vector<Camera> cameras =
      (ext == ".yaml" || ext == ".yml" || ext == ".json") ? read_calibration(o.calib) : import_qualisys(o.calib);
  if (o.view < 0 || o.view >= static_cast<int>(cameras.size()))
    throw Error(fmt::format("{}: no view {} (the calibration has {} cameras)", o.calib.string(), o.view, cameras.size()));
  Camera c = cameras[static_cast<std::size_t>(o.view)];
  fit_to_video(c, info.width, info.height, o.video.string());
  return c;
}

std::string frame_name(int index) { return fmt::format("{:06d}.png", index); }

// The frame dimmed, with our mask in green, MOG2's in magenta, both in white.
cv::Mat comparison(const cv::Mat& bgr, const cv::Mat& ours, const cv::Mat& theirs) {
  cv::Mat out = bgr * 0.45;
  for (int y = 0; y < out.rows; ++y)
    for (int x = 0; x < out.cols; ++x) {
      const bool a = ours.at<std::uint8_t>(y, x) != 0, b = theirs.at<std::uint8_t>(y, x) != 0;
      if (a && b) out.at<cv::Vec3b>(y, x) = {255, 255, 255};
      else if (a) out.at<cv::Vec3b>(y, x) = {0, 220, 0};
      else if (b) out.at<cv::Vec3b>(y, x) = {220, 0, 220};
    }
  return out;
}

std::unique_ptr<Renderer> embree_renderer() {
  RendererOptions options;
  options.backend = "embree";
  return make_renderer(options);
}

// The appearance model driven by the true poses: initialised from the first observed frame,
// updated by eq. (12) (with split and merge) on every later one.
class AppearanceRun {
public:
  AppearanceRun(const std::filesystem::path& bvh_path, int start)
      : path_(bvh_path), start_(start), bvh_(read_bvh(bvh_path)), body_(build_body_model(bvh_.skeleton)),
        renderer_(embree_renderer()) {}

  AppearanceSummary step(const ViewObserver& observer, int index) {
    if (index >= bvh_.motion.frame_count)
      throw Error(fmt::format("{}: no pose for video frame {} (the motion has {} frames)", path_.string(), index,
                              bvh_.motion.frame_count));
    const Camera views[1] = {observer.camera()};
    const ViewObservation observations[1] = {observer.view()};
    const std::span<const double> pose = bvh_.motion.frame(index);
    const AppearanceSummary s = model_.initialised()
                                    ? model_.update(*renderer_, bvh_.skeleton, body_, pose, views, observations)
                                    : model_.initialise(*renderer_, bvh_.skeleton, body_, pose, views, observations);
    points_.emplace_back(index, s.groups);
    splits_ += s.splits;
    merges_ += s.merges;
    return s;
  }

  nlohmann::json summary() const {
    if (points_.empty()) throw Error(fmt::format("--appearance-start {}: no frame of the range is at or after it", start_));
    const auto [lo, hi] = std::minmax_element(points_.begin(), points_.end(),
                                              [](const auto& a, const auto& b) { return a.second < b.second; });
    return {{"truth", path_.string()}, {"first_groups", points_.front().second}, {"last_groups", points_.back().second},
            {"min_groups", lo->second}, {"max_groups", hi->second}, {"splits", splits_}, {"merges", merges_}};
  }
  std::string text() const {
    const nlohmann::json j = summary();
    return fmt::format("appearance: {} groups at the first frame, {} at the last (range {}-{}; {} splits, {} merges)\n",
                       j["first_groups"].dump(), j["last_groups"].dump(), j["min_groups"].dump(), j["max_groups"].dump(),
                       splits_, merges_);
  }
  void plot(const std::filesystem::path& png) const {
    PlotSeries series{"groups", 0, 0, {}};
    for (const auto& [frame, groups] : points_) series.points.emplace_back(frame, groups);
    write_line_plot(png, {PlotPanel{"appearance groups", {series}}}, "frame", "groups");
  }

private:
  std::filesystem::path path_;
  int start_;
  BvhFile bvh_;
  BodyModel body_;
  std::unique_ptr<Renderer> renderer_;
  AppearanceModel model_;
  std::vector<std::pair<int, int>> points_;   // (frame, groups)
  int splits_ = 0, merges_ = 0;
};

const CommandRegistrar observe_registrar(66, [](CLI::App& app) {
  auto o = std::make_shared<ObserveCommandOptions>();
  auto* cmd = app.add_subcommand("observe", "Run the observation stage alone: foreground, masks, edges, colour bins");
  cmd->add_option("--video", o->video, "video file, image, image folder or numbered pattern (frames/img_%04d.png, docs/observation.md)")->required();
  cmd->add_option("--calib", o->calib, "camera calibration (OpenCV YAML, or Qualisys .qca.txt); none: no undistortion");
  cmd->add_option("--view", o->view, "camera of the calibration (0-based)")->capture_default_str();
  cmd->add_option("--frames", o->frames, "frame range A:B[:STEP], half-open (default: all)");
  cmd->add_option("--work-size", o->work_size, "working size WxH (default: the video's)");
  cmd->add_option("--init", o->init, "background from the temporal 'median' of the first --init-frames frames, or "
                                      "their 'mean' (empty frames)")
      ->capture_default_str();
  cmd->add_option("--init-frames", o->init_frames, "frames of the range the background starts from")->capture_default_str();
  cmd->add_option("--learning-rate", o->learning_rate, "background update rate")->capture_default_str();
  cmd->add_option("--threshold", o->threshold, "Mahalanobis distance at which p_f = 0.5")->capture_default_str();
  cmd->add_option("--foreground-at", o->foreground_at,
                  "p_f at the 'input' size, area-averaged to the working size, or at the 'work' size from the "
                  "downscaled frame")
      ->capture_default_str();
  cmd->add_option("--masks", o->masks,
                  "true 0/255 masks NNNNNN.png (synth's masks/cam<K>): each frame's soft IoU with the foreground map "
                  "(the mask area-averaged to the working size)");
  cmd->add_flag("--shadow-robust", o->shadow_robust, "chromaticity distance only where the intensity drops");
  cmd->add_option("--edges", o->edges, "canny or gradient")->capture_default_str();
  cmd->add_flag("--moving-edges", o->moving_edges, "Menezes' moving-edge distance min(I_DT, K I'_DT)");
  cmd->add_flag("--mog2", o->mog2, "also run OpenCV's MOG2: the IoU of the masks per frame, and DIR/mog2/ comparison images");
  cmd->add_option("--appearance", o->appearance,
                  "true poses (BVH, frame k = video frame k, e.g. synth's truth.bvh): run the appearance model from them "
                  "and report its groups per frame (Roberts Fig. 8; needs --calib)");
  cmd->add_option("--appearance-start", o->appearance_start,
                  "with --appearance: the video frame it starts at (e.g. after synth's --empty-frames)")
      ->capture_default_str();
  cmd->add_option("--groups-plot", o->groups_plot, "with --appearance: plot the groups per frame here (PNG)");
  cmd->add_option("--out", o->out, "output folder (written whole or not at all; must be missing or empty)")->required();
  cmd->add_flag("--force", o->force, "replace an earlier observe output at --out");
  cmd->add_flag("--json", o->json, "print the summary as one JSON object");
  cmd->callback([o] {
    const FrameRange range = o->frames.empty() ? FrameRange{} : parse_frame_range(o->frames);
    if (o->init != "median" && o->init != "mean")
      throw Error(fmt::format("--init '{}': expected median or mean", o->init));
    if (o->init_frames < 1) throw Error("--init-frames must be >= 1");
    if (o->edges != "canny" && o->edges != "gradient")
      throw Error(fmt::format("--edges '{}': expected canny or gradient", o->edges));
    if (o->foreground_at != "input" && o->foreground_at != "work")
      throw Error(fmt::format("--foreground-at '{}': expected input or work", o->foreground_at));
    if (!o->masks.empty() && !is_folder(o->masks))
      throw Error(fmt::format("--masks {}: not a folder", o->masks.string()));
    ObserverOptions options;
    options.foreground_at_input = o->foreground_at == "input";
    if (!o->work_size.empty()) options.work_size = parse_work_size(o->work_size);
    options.background.learning_rate = o->learning_rate;
    options.background.threshold = o->threshold;
    options.background.shadow_robust = o->shadow_robust;
    options.edge.method = o->edges == "canny" ? EdgeMethod::Canny : EdgeMethod::Gradient;
    options.edge.moving = o->moving_edges;
    options.validate();
    if (!o->groups_plot.empty() && o->appearance.empty()) throw Error("--groups-plot needs --appearance");
    if (!o->appearance.empty() && o->calib.empty()) throw Error("--appearance needs --calib (the pose's camera)");
    if (!o->groups_plot.empty()) {
      const std::filesystem::path inputs[] = {o->video, o->calib, o->appearance};
      check_not_an_input(o->groups_plot, inputs);
    }
    std::unique_ptr<AppearanceRun> appearance;
    if (!o->appearance.empty()) appearance = std::make_unique<AppearanceRun>(o->appearance, o->appearance_start);

    const VideoInfo info = probe_video(o->video);
    // The background's first frames are held at the input size, 3 bytes a pixel.
    check_memory(fmt::format("observe: --init-frames {} of {}x{}", o->init_frames, info.width, info.height),
                 static_cast<double>(std::min(o->init_frames, std::max(info.frame_count, 1))) * info.width * info.height * 3.0);
    const Camera camera = video_camera(*o, info);
    ViewObserver observer(camera, options);
    {
      // The background's start: the first frames of the range.
      MultiViewReader reader({o->video}, range);
      std::vector<cv::Mat> frames, leading;
      int index = 0;
      while (static_cast<int>(leading.size()) < o->init_frames && reader.read(frames, index))
        leading.push_back(frames[0].clone());
      if (leading.empty()) throw Error(fmt::format("{}: no frames in the range {}", o->video.string(), range.to_string()));
      observer.initialise_background(leading, o->init == "median" ? BackgroundInit::Median : BackgroundInit::Mean);
    }

    // Everything goes to a temporary folder moved into place at the end.
    OutputFolder folder(o->out, "observe", o->force);
    const std::filesystem::path& tmp = folder.path();
    for (const char* sub : {"foreground", "mask", "edges", "bins"}) create_output_folder(tmp / sub);
    if (o->mog2) create_output_folder(tmp / "mog2");
    {
      MultiViewReader reader({o->video}, range);
      std::vector<cv::Mat> frames;
      int index = 0, count = 0;
      ObserveTimes sum;
      double fg_fraction = 0.0, iou_sum = 0.0;
      int iou_frames = 0;
      MaskAgreement truth_sum;
      int truth_frames = 0;
      nlohmann::json per_frame = nlohmann::json::array();
      cv::Ptr<cv::BackgroundSubtractorMOG2> mog2;
      if (o->mog2) mog2 = cv::createBackgroundSubtractorMOG2(500, 16.0, false);
      cv::Mat theirs;
      while (reader.read(frames, index)) {
        TempFolder::throw_if_interrupted();
        observer.observe(frames[0]);
        const ObserveTimes& t = observer.times();
        sum.undistort_ms += t.undistort_ms;
        sum.resize_ms += t.resize_ms;
        sum.bins_ms += t.bins_ms;
        sum.background_ms += t.background_ms;
        sum.edges_ms += t.edges_ms;
        sum.total_ms += t.total_ms;
        sum.cpu_ms += t.cpu_ms;
        sum.bins_cpu_ms += t.bins_cpu_ms;
        sum.background_cpu_ms += t.background_cpu_ms;
        sum.edges_cpu_ms += t.edges_cpu_ms;
        const double fraction = static_cast<double>(cv::countNonZero(observer.mask())) / observer.mask().total();
        fg_fraction += fraction;
        nlohmann::json record = {{"frame", index}, {"ms", t.total_ms}, {"foreground_fraction", fraction}};
        if (mog2) {
          mog2->apply(observer.working_image(), theirs);
          const double iou = mask_iou(observer.mask(), theirs);
          record["mog2_iou"] = iou >= 0.0 ? nlohmann::json(iou) : nlohmann::json(nullptr);
          if (iou >= 0.0) iou_sum += iou, ++iou_frames;
          write_image_atomic(tmp / "mog2" / frame_name(index), comparison(observer.working_image(), observer.mask(), theirs));
        }
        if (!o->masks.empty()) {
          // Frames without a mask file, and empty masks (no person yet), are not compared.
          const std::filesystem::path file = o->masks / frame_name(index);
          const cv::Mat truth = path_exists(file) ? read_image(file, cv::IMREAD_GRAYSCALE, "mask") : cv::Mat();
          if (!truth.empty() && cv::countNonZero(truth) > 0) {
            const MaskAgreement a = foreground_agreement(observer.foreground(), truth);
            record["truth"] = {{"soft_iou", a.soft_iou}, {"foreground_sum", a.foreground_sum}, {"mask_sum", a.mask_sum}};
            truth_sum.soft_iou += a.soft_iou;
            truth_sum.foreground_sum += a.foreground_sum;
            truth_sum.mask_sum += a.mask_sum;
            ++truth_frames;
          }
        }
        if (appearance && index >= o->appearance_start) {
          const AppearanceSummary a = appearance->step(observer, index);
          record["appearance"] = {{"groups", a.groups}, {"merges", a.merges}, {"splits", a.splits},
                                  {"observed_regions", a.observed_regions}};
        }
        per_frame.push_back(record);
        const std::string name = frame_name(index);
        const cv::Mat bins(observer.work_size(), CV_16U, const_cast<std::uint16_t*>(observer.bins().data()));
        write_images_atomic({{tmp / "foreground" / name, observer.foreground()},
                             {tmp / "mask" / name, observer.mask()},
                             {tmp / "edges" / name, observer.edge_distance()},
                             {tmp / "bins" / name, bins}});
        if (++count % 25 == 0) std::cerr << fmt::format("observe: {} frames (frame {})\n", count, index);
      }
      if (count == 0) throw Error(fmt::format("{}: no frames in the range {}", o->video.string(), range.to_string()));
      const auto mean = [count](double v) { return v / count; };
      nlohmann::json summary = {
          {"video", o->video.string()},
          {"frames", count},
          {"range", range.to_string()},
          {"input_size", {info.width, info.height}},
          {"work_size", {observer.work_size().width, observer.work_size().height}},
          {"init", {{"mode", o->init}, {"frames", o->init_frames}}},
          {"foreground_at", o->foreground_at},
          {"ms_per_frame", mean(sum.total_ms)},
          {"cpu_ms_per_frame", mean(sum.cpu_ms)},
          {"stages_ms",
           {{"undistort", mean(sum.undistort_ms)},
            {"resize", mean(sum.resize_ms)},
            {"bins", mean(sum.bins_ms)},
            {"background_and_foreground", mean(sum.background_ms)},
            {"edges_and_distance", mean(sum.edges_ms)}}},
          {"stages_cpu_ms",
           {{"bins", mean(sum.bins_cpu_ms)},
            {"background_and_foreground", mean(sum.background_cpu_ms)},
            {"edges_and_distance", mean(sum.edges_cpu_ms)}}},
          {"foreground_fraction", mean(fg_fraction)},
          {"per_frame", per_frame}};
      if (appearance) {
        summary["appearance"] = appearance->summary();
        if (!o->groups_plot.empty()) appearance->plot(o->groups_plot);
      }
      if (!o->masks.empty()) {
        if (truth_frames == 0) throw Error(fmt::format("--masks {}: no frame of the range has a non-empty mask", o->masks.string()));
        summary["truth"] = {{"frames_compared", truth_frames},
                            {"mean_soft_iou", truth_sum.soft_iou / truth_frames},
                            {"mean_foreground_sum", truth_sum.foreground_sum / truth_frames},
                            {"mean_mask_sum", truth_sum.mask_sum / truth_frames}};
      }
      if (mog2) summary["mog2"] = {{"mean_iou", iou_frames > 0 ? iou_sum / iou_frames : 0.0}, {"frames_compared", iou_frames}};
      write_file_atomic(tmp / "summary.json", [&](std::ostream& s) { s << summary.dump(2) << "\n"; });
      folder.commit();
      nlohmann::json brief = summary;
      brief.erase("per_frame");
      std::string text = fmt::format("observe: {} frames at {}x{}, {:.2f} ms per frame (undistort {:.2f}, resize {:.2f}, "
                                     "bins {:.2f}, background {:.2f}, edges {:.2f}; {:.2f} ms CPU), foreground {:.1f}%\n",
                                     count, observer.work_size().width, observer.work_size().height, mean(sum.total_ms),
                                     mean(sum.undistort_ms), mean(sum.resize_ms), mean(sum.bins_ms),
                                     mean(sum.background_ms), mean(sum.edges_ms), mean(sum.cpu_ms), 100.0 * mean(fg_fraction));
      if (appearance) text += appearance->text();
      if (!o->masks.empty())
        text += fmt::format("true masks: mean soft IoU {:.3f} over {} frames (foreground {:.1f} px against mask {:.1f} px a frame)\n",
                            truth_sum.soft_iou / truth_frames, truth_frames, truth_sum.foreground_sum / truth_frames,
                            truth_sum.mask_sum / truth_frames);
      if (mog2) text += fmt::format("MOG2 cross-check: mean IoU {:.3f} over {} frames\n", iou_frames > 0 ? iou_sum / iou_frames : 0.0, iou_frames);
      text += fmt::format("wrote {}\n", o->out.string());
      emit(o->json, brief, text);
    }
  });
});

}  // namespace
}  // namespace hypotrack::cli
