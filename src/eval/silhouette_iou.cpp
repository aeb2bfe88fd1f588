#include "hypotrack/eval/silhouette_iou.hpp"

#include <algorithm>
#include <fmt/format.h>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/background_segm.hpp>

#include "hypotrack/io/bvh.hpp"
#include "hypotrack/io/frames.hpp"
#include "hypotrack/model/body_model.hpp"
#include "hypotrack/observe/observer.hpp"
#include "hypotrack/render/renderer.hpp"
#include "hypotrack/track/shape_fit.hpp"
#include "hypotrack/track/track_output.hpp"
#include "hypotrack/util/atomic_file.hpp"
#include "hypotrack/util/error.hpp"
#include "hypotrack/util/temp_folder.hpp"
#include "hypotrack/util/text_file.hpp"
#include "hypotrack/util/limits.hpp"

namespace hypotrack {
namespace {

// Per-pixel, per-channel median of 8-bit BGR frames.
cv::Mat temporal_median(const std::vector<const cv::Mat*>& frames) {
  const cv::Mat& first = *frames.front();
  cv::Mat out(first.size(), CV_8UC3);
  const std::size_t n = frames.size();
  std::vector<std::uint8_t> values(n);
  const int count = first.rows * first.cols * 3;
  for (int i = 0; i < count; ++i) {
    for (std::size_t k = 0; k < n; ++k) values[k] = frames[k]->data[i];
    std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(n / 2), values.end());
    out.data[i] = values[n / 2];
  }
  return out;
}

std::vector<cv::Mat> median_foreground(const std::vector<cv::Mat>& frames, const SilhouetteIouOptions& o) {
  const std::size_t every = std::max<std::size_t>(1, frames.size() / static_cast<std::size_t>(o.median_frames));
  std::vector<const cv::Mat*> picked;
  for (std::size_t k = 0; k < frames.size(); k += every) picked.push_back(&frames[k]);
  const cv::Mat median = temporal_median(picked);
  std::vector<cv::Mat> out;
  for (const cv::Mat& f : frames) {
    cv::Mat diff, channels[3], largest;
    cv::absdiff(f, median, diff);
    cv::split(diff, channels);
    cv::max(channels[0], channels[1], largest);
    cv::max(largest, channels[2], largest);
    out.push_back(largest > o.median_threshold);
  }
  return out;
}

std::vector<cv::Mat> mog2_foreground(const std::vector<cv::Mat>& frames, const SilhouetteIouOptions& o) {
  const auto mog2 = cv::createBackgroundSubtractorMOG2(o.mog2_history, o.mog2_var_threshold, false);
  std::vector<cv::Mat> out;
  for (const cv::Mat& f : frames) {
    cv::Mat mask;
    mog2->apply(f, mask);
    out.push_back(mask > 127);
  }
  return out;
}

// The foreground components that hold at least one model pixel (non-zero), 0/255.
cv::Mat touching_components(const cv::Mat& model, const cv::Mat& foreground) {
  cv::Mat labels;
  const int n = cv::connectedComponents(foreground, labels, 8, CV_32S);
  std::vector<std::uint8_t> keep(static_cast<std::size_t>(n), 0);
  for (int y = 0; y < model.rows; ++y)
    for (int x = 0; x < model.cols; ++x)
      if (model.at<std::uint8_t>(y, x) != 0) keep[static_cast<std::size_t>(labels.at<int>(y, x))] = 1;
  keep[0] = 0;
  cv::Mat out(foreground.size(), CV_8U);
  for (int y = 0; y < out.rows; ++y)
    for (int x = 0; x < out.cols; ++x) out.at<std::uint8_t>(y, x) = keep[static_cast<std::size_t>(labels.at<int>(y, x))] ? 255 : 0;
  return out;
}

cv::Mat binary(const cv::Mat& m) { return m != 0; }

// What a track's summary.json says about how it tracked: the cameras (track --cameras; empty: all
// the calibration's), the body mapping file (track --body; empty: the built-in one) and the
// fitted shape per part name (track --fit-shape; null without). A folder without summary.json
// gives none of them.
struct TrackedSetup {
  std::vector<std::string> cameras;
  std::filesystem::path body;
  nlohmann::json shape;
};

TrackedSetup tracked_setup(const std::filesystem::path& summary_json) {
  TrackedSetup setup;
  std::error_code ec;
  if (!std::filesystem::exists(summary_json, ec)) return setup;
  const std::string text = read_text_file(summary_json, text_kind::kTrackSummary);
  try {
    const nlohmann::json j = nlohmann::json::parse(text);
    if (j.contains("cameras")) setup.cameras = j.at("cameras").get<std::vector<std::string>>();
    if (j.contains("body") && j.at("body").is_string()) setup.body = j.at("body").get<std::string>();
    if (j.contains("shape_fit") && j.at("shape_fit").is_object()) setup.shape = j.at("shape_fit").at("shape");
  } catch (const nlohmann::json::exception& e) {
    throw Error(fmt::format("{}: not a track summary ({})", summary_json.string(), e.what()));
  }
  return setup;
}

// The body the track scored with: the mapping with the fitted shape applied, part by part.
BodyModel tracked_body(const Skeleton& skeleton, const std::filesystem::path& mapping, const nlohmann::json& shape,
                       const std::filesystem::path& summary_json) {
  BodyModel body = build_body_model(skeleton, mapping);
  if (shape.is_null()) return body;
  std::vector<PartShape> parts(body.parts.size());
  try {
    for (std::size_t p = 0; p < body.parts.size(); ++p) {
      const auto it = shape.find(body.parts[p].name);
      if (it == shape.end()) continue;
      const auto r = it->at("radius").get<std::vector<double>>();
      const auto t = it->at("shift").get<std::vector<double>>();
      if (r.size() != 2 || t.size() != 3) throw Error("radius needs 2 values and shift 3");
      parts[p] = {{r[0], r[1]}, it->at("length").get<double>(), {t[0], t[1], t[2]}};
    }
  } catch (const std::exception& e) {
    throw Error(fmt::format("{}: shape_fit.shape: {}", summary_json.string(), e.what()));
  }
  return shaped_body(body, parts);
}

std::vector<int> tracked_frames(const std::filesystem::path& jsonl) {
  std::error_code ec;
  if (!std::filesystem::exists(jsonl, ec)) throw Error(fmt::format("{}: no such file (is it a hypotrack track folder?)", jsonl.string()));
  std::ifstream in = open_text_file(jsonl, text_kind::kRecords);
  std::vector<int> frames;
  int line_no = 0;
  for (std::string line; read_record_line(in, line, jsonl, line_no + 1, text_kind::kRecords);) {
    ++line_no;
    try {
      const nlohmann::json j = nlohmann::json::parse(line);
      frames.push_back(j.at("frame").get<int>());
    } catch (const nlohmann::json::exception& e) {
      throw Error(fmt::format("{}:{}: not a frames.jsonl line ({})", jsonl.string(), line_no, e.what()));
    }
    if (frames.size() > 1 && frames.back() <= frames[frames.size() - 2])
      throw Error(fmt::format("{}:{}: frame {} does not follow frame {}", jsonl.string(), line_no, frames.back(),
                              frames[frames.size() - 2]));
  }
  if (frames.empty()) throw Error(fmt::format("{}: no tracked frames", jsonl.string()));
  return frames;
}

}  // namespace

void SilhouetteIouOptions::validate() const {
  if (method != "median" && method != "mog2")
    throw Error(fmt::format("silhouette IoU: method '{}' is not one of median, mog2", method));
  if (work_size.width < 0 || work_size.height < 0 || (work_size.width == 0) != (work_size.height == 0))
    throw Error(fmt::format("silhouette IoU: work_size {}x{} must be positive", work_size.width, work_size.height));
  if (!(scale > 0.0 && scale <= 1.0)) throw Error(fmt::format("silhouette IoU: scale {} must be in (0, 1]", scale));
  if (median_frames < 1) throw Error(fmt::format("silhouette IoU: median_frames {} must be at least 1", median_frames));
  if (!(median_threshold >= 0.0 && median_threshold < 255.0))
    throw Error(fmt::format("silhouette IoU: median_threshold {} must be in [0, 255)", median_threshold));
  if (mog2_history < 1) throw Error(fmt::format("silhouette IoU: mog2_history {} must be at least 1", mog2_history));
  if (!(mog2_var_threshold > 0.0))
    throw Error(fmt::format("silhouette IoU: mog2_var_threshold {} must be positive", mog2_var_threshold));
  if (open_px < 0) throw Error(fmt::format("silhouette IoU: open_px {} must be >= 0", open_px));
  check_limit("silhouette IoU: open_px", open_px, kMaxKernelPixels);
  check_limit("silhouette IoU: median_frames", median_frames, kMaxFrames);
  check_limit("silhouette IoU: mog2_history", mog2_history, kMaxFrames);
}

std::vector<cv::Mat> independent_foreground(const std::vector<cv::Mat>& frames, const SilhouetteIouOptions& options) {
  options.validate();
  if (frames.empty()) throw Error("silhouette IoU: no frames");
  std::vector<cv::Mat> masks = options.method == "mog2" ? mog2_foreground(frames, options) : median_foreground(frames, options);
  if (options.open_px > 0) {
    const cv::Mat kernel = cv::getStructuringElement(cv::MORPH_RECT, {options.open_px, options.open_px});
    for (cv::Mat& m : masks) cv::morphologyEx(m, m, cv::MORPH_OPEN, kernel);
  }
  return masks;
}

double mask_iou_with_model(const cv::Mat& model, const cv::Mat& foreground, bool keep_touching) {
  if (model.size() != foreground.size()) throw Error("silhouette IoU: model and foreground masks differ in size");
  const cv::Mat m = binary(model);
  const cv::Mat f = keep_touching ? touching_components(m, binary(foreground)) : binary(foreground);
  const int both = cv::countNonZero(m & f), either = cv::countNonZero(m | f);
  return either == 0 ? 1.0 : static_cast<double>(both) / either;
}

cv::Mat iou_picture(const cv::Mat& frame, const cv::Mat& model, const cv::Mat& foreground, bool keep_touching) {
  const cv::Mat m = binary(model), all = binary(foreground);
  const cv::Mat f = keep_touching ? touching_components(m, all) : all;
  cv::Mat out = frame * 0.4;
  out.setTo(cv::Scalar(128, 128, 128), all & ~f);
  out.setTo(cv::Scalar(255, 0, 255), f & ~m);
  out.setTo(cv::Scalar(0, 255, 0), m & ~f);
  out.setTo(cv::Scalar(255, 255, 255), m & f);
  return out;
}

SilhouetteIouReport evaluate_silhouette_iou(const std::filesystem::path& track_dir,
                                            const std::vector<std::filesystem::path>& videos,
                                            const std::filesystem::path& calib, const std::filesystem::path& body_file,
                                            const SilhouetteIouOptions& options, double threshold,
                                            const std::filesystem::path& pictures) {
  options.validate();
  const BvhFile motion = read_bvh(track_dir / "motion.bvh");
  SilhouetteIouReport report;
  report.threshold = threshold;
  report.frames = tracked_frames(track_dir / "frames.jsonl");
  if (static_cast<int>(report.frames.size()) != motion.motion.frame_count)
    throw Error(fmt::format("{}: {} frames, but frames.jsonl has {} lines", (track_dir / "motion.bvh").string(),
                            motion.motion.frame_count, report.frames.size()));
  const TrackedSetup setup = tracked_setup(track_dir / "summary.json");
  const std::filesystem::path mapping = body_file.empty() ? setup.body : body_file;
  const BodyModel body = tracked_body(motion.skeleton, mapping, setup.shape, track_dir / "summary.json");
  report.body = mapping.empty() ? "built-in" : mapping.string();
  report.fitted_shape = !setup.shape.is_null();
  const std::vector<Camera> calibrated = cameras_for_videos(calib, videos, setup.cameras);
  const VideoInfo info = probe_video(videos[0]);
  if (report.frames.back() >= info.frame_count)
    throw Error(fmt::format("{}: frame {} is tracked, but {} has {} frames", (track_dir / "frames.jsonl").string(),
                            report.frames.back(), videos[0].string(), info.frame_count));

  // Working-size views: undistorted, downscaled, as the tracker sees them (but its own sizes).
  std::vector<Camera> views;
  for (const Camera& c : calibrated) {
    const cv::Size size = options.work_size.width > 0
                              ? options.work_size
                              : cv::Size(static_cast<int>(std::lround(c.width * options.scale)),
                                         static_cast<int>(std::lround(c.height * options.scale)));
    if (size.width > c.width || size.height > c.height)
      throw Error(fmt::format("silhouette IoU: work_size {}x{} is larger than camera '{}' ({}x{})", size.width, size.height,
                              c.name, c.width, c.height));
    views.push_back(scaled_camera(c, size.width, size.height));
    views.back().distortion = {};
  }
  report.work_size = {views[0].width, views[0].height};
  // A view's frames are held at the working size (3 bytes a pixel) with their foreground masks,
  // and the model's mask of every view and tracked frame (1 byte a pixel each).
  check_memory("silhouette IoU", static_cast<double>(report.work_size.area()) *
                                     (4.0 * info.frame_count + static_cast<double>(report.frames.size() * views.size())));

  RendererOptions ro;
  ro.backend = "embree";   // the reference renderer: the figure does not depend on the device
  const auto renderer = make_renderer(ro);
  std::vector<cv::Mat> model_masks(report.frames.size() * views.size());
  for (std::size_t k = 0; k < report.frames.size(); ++k) {
    BatchResult result;
    renderer->render(label_request(motion.skeleton, body, motion.motion.frame(static_cast<int>(k)), views), result);
    for (std::size_t v = 0; v < views.size(); ++v) {
      const cv::Mat labels(views[v].height, views[v].width, CV_32S,
                           const_cast<std::uint32_t*>(result.labels.data() + result.image_offsets[v]));
      model_masks[k * views.size() + v] = labels != 0;
    }
  }

  report.iou.assign(views.size(), {});
  for (std::size_t v = 0; v < views.size(); ++v) {
    report.views.push_back(calibrated[v].name);
    const Undistorter undistort(calibrated[v]);
    std::vector<cv::Mat> frames;
    VideoReader reader(videos[v]);
    for (cv::Mat raw; reader.read(raw);) {
      if (raw.empty())
        throw Error(fmt::format("{}: frame {}: a corrupt frame ({}); silhouette-iou needs every frame", videos[v].string(),
                                reader.next_index() - 1, reader.damaged() ? "decoded with errors" : "cannot decode"));
      cv::Mat small;
      cv::resize(undistort.apply(raw), small, {views[v].width, views[v].height}, 0, 0, cv::INTER_AREA);
      frames.push_back(small);
    }
    const std::vector<cv::Mat> foreground = independent_foreground(frames, options);
    for (std::size_t k = 0; k < report.frames.size(); ++k) {
      const auto f = static_cast<std::size_t>(report.frames[k]);
      if (f >= foreground.size())
        throw Error(fmt::format("{}: frame {} is tracked, but the video ends at {}", videos[v].string(), f, foreground.size()));
      const cv::Mat& model = model_masks[k * views.size() + v];
      report.iou[v].push_back(mask_iou_with_model(model, foreground[f], options.keep_touching));
      if (!pictures.empty()) {
        TempFolder::throw_if_interrupted();
        const auto dir = pictures / fmt::format("cam{}", v + 1);
        create_output_folder(dir);
        write_image_atomic(dir / fmt::format("{:06}.png", f), iou_picture(frames[f], model, foreground[f], options.keep_touching));
      }
    }
  }

  double sum = 0;
  report.overall_min = 1.0;
  for (const auto& per_view : report.iou) {
    const double lo = *std::min_element(per_view.begin(), per_view.end());
    double s = 0;
    for (double x : per_view) {
      s += x;
      report.below_threshold += x < threshold ? 1 : 0;
    }
    report.min.push_back(lo);
    report.mean.push_back(s / static_cast<double>(per_view.size()));
    report.overall_min = std::min(report.overall_min, lo);
    sum += s;
  }
  report.overall_mean = sum / static_cast<double>(report.iou.size() * report.frames.size());
  return report;
}

}  // namespace hypotrack
