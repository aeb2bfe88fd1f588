#pragma once
// One view's observation pipeline: undistort with the view's calibration, downscale to
// the working size, colour bins, background model and foreground p_f, edge distance. One object
// per view, fed frame by frame; view() hands the renderer spans into this object's buffers.
#include <cstdint>
#include <opencv2/core.hpp>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "hypotrack/io/frames.hpp"
#include "hypotrack/model/camera.hpp"
#include "hypotrack/observe/background.hpp"
#include "hypotrack/observe/edges.hpp"
#include "hypotrack/observe/view_observation.hpp"

namespace hypotrack {

struct ObserverOptions {
  cv::Size work_size{0, 0};   // working size; {0, 0}: from `scale`
  double scale = 1.0;         // working size = round(scale × calibrated size) when work_size is 0
  bool undistort = true;
  // p_f at the input resolution, area-averaged down to the working size: an edge pixel of the
  // working image then holds the share of the person it covers, not the 0/1 verdict on a colour
  // mix. Off by default: it matches true masks better but tracked no better (docs/observation.md).
  bool foreground_at_input = false;
  BackgroundOptions background;
  bool edges = true;          // compute the edge distance image
  EdgeOptions edge;
  void validate() const;      // throws Error naming the bad field
};

// The smallest side of a working (or synthetic) image: below it a person is a few pixels, and
// the MP4 encoder of the overlays refuses the size.
constexpr int kMinWorkSide = 16;

// "WxH" → size, each side at least kMinWorkSide; throws Error naming the option and the text otherwise.
cv::Size parse_work_size(std::string_view text, std::string_view option = "--work-size");

// Soft IoU Σ min(p, m) / Σ max(p, m) of a foreground map (p_f × 255, CV_8U) with a true 0/255
// mask of any size, area-averaged to the map's size first (an edge pixel's share of the person).
// Also the two sums in pixels. Throws Error on a type mismatch.
struct MaskAgreement {
  double soft_iou = 0.0, foreground_sum = 0.0, mask_sum = 0.0;
};
MaskAgreement foreground_agreement(const cv::Mat& foreground, const cv::Mat& mask);

// A camera for an image resized to width × height: K scales with the image (pixel centres at
// u + 0.5 stay centres), extrinsics and distortion stay.
Camera scaled_camera(const Camera& camera, int width, int height);

struct ObserveTimes {
  double undistort_ms = 0, resize_ms = 0, bins_ms = 0, background_ms = 0, edges_ms = 0, total_ms = 0;  // wall clock
  double cpu_ms = 0;   // CPU time of the whole process during observe(), all threads: less sensitive to a loaded machine
  double bins_cpu_ms = 0, background_cpu_ms = 0, edges_cpu_ms = 0;   // the same, per stage
};

class ViewObserver {
public:
  // `calibrated_camera` is the camera of the input frames (distortion included).
  ViewObserver(const Camera& calibrated_camera, const ObserverOptions& options);
  const ObserverOptions& options() const { return options_; }
  const Camera& camera() const { return camera_; }   // scaled to the working size, no distortion: renders line up
  const Camera& calibrated_camera() const { return calibrated_; }   // of the input frames
  cv::Size work_size() const { return {camera_.width, camera_.height}; }

  // Background from leading empty frames (BackgroundInit::Mean) or a temporal median over the
  // clip (BackgroundInit::Median), frames as read (calibrated size, BGR).
  // Where the background is unknown (BackgroundModel::unknown_mask) at the working size.
  cv::Mat unknown_at_work() const;
  // `person`: masks of where the person may be in each frame (BackgroundModel::initialise), at the input size.
  void initialise_background(std::span<const cv::Mat> frames, BackgroundInit mode = BackgroundInit::Median,
                             std::span<const cv::Mat> person = {});
  // Undistort, downscale, bins, foreground, edges; updates the background. Throws Error when the
  // frame is not the calibrated size or not 8-bit BGR.
  void observe(const cv::Mat& bgr);
  // Spans into this object's buffers, valid until the next observe().
  ViewObservation view() const;
  bool observed() const { return !working_.empty(); }

  const cv::Mat& working_image() const { return working_; }   // undistorted, scaled BGR
  const cv::Mat& foreground() const { return probability_; }  // p_f × 255, CV_8U, working size
  const cv::Mat& mask() const { return mask_; }               // 0/255, working size (area share ≥ ½ with foreground_at_input)
  const cv::Mat& edges() const { return edge_map_; }          // 0/255
  const cv::Mat& edge_distance() const { return edge_distance_; }
  std::span<const std::uint16_t> bins() const { return bins_; }
  const ObserveTimes& times() const { return times_; }        // of the last observe()
  const BackgroundModel& background() const { return background_; }

  // Bytes held by this object's images and models (the state that scales with the frame size).
  std::size_t memory_bytes() const;

  // The background model for checkpoints (cv::FileStorage, YAML or JSON by extension).
  void write_state(cv::FileStorage& fs) const;
  void read_state(const cv::FileNode& node);
  // The same as raw bytes (BackgroundModel::to_bytes): what the tracker's checkpoints hold.
  std::vector<std::uint8_t> state_bytes() const { return background_.to_bytes(); }
  void read_state_bytes(std::span<const std::uint8_t> bytes);   // throws Error for another model size

private:
  cv::Mat undistort(const cv::Mat& bgr);         // checks the frame; undistorted at the input size
  cv::Mat resize_to_work(const cv::Mat& image);  // into the working size
  bool background_at_input() const;              // the background model runs at the input size
  cv::Mat background_image_of(const cv::Mat& bgr);   // the frame as the background model sees it
  void check_restored_size() const;      // throws Error when a restored background is not the working size

  ObserverOptions options_;
  Camera calibrated_, camera_;
  Undistorter undistorter_;
  BackgroundModel background_;
  EdgeExtractor edge_extractor_;
  cv::Mat working_, probability_, mask_, edge_map_, edge_distance_;
  cv::Mat input_probability_, input_mask_;   // at the input size, with foreground_at_input
  std::vector<std::uint16_t> bins_;
  ObserveTimes times_;
};

// A view's observation at a smaller size, derived from its observer's working images (area
// averaging: the colour bins of the averaged colours, the averaged p_f): the coarse-to-fine
// search scores its early stages against it, with cameras scaled the same way.
class CoarseObservation {
public:
  CoarseObservation(const Camera& working_camera, cv::Size size);
  void update(const ViewObserver& observer);   // after each observe()
  const Camera& camera() const { return camera_; }
  ViewObservation view() const;

private:
  Camera camera_;
  cv::Size size_;
  cv::Mat image_, foreground_;
  std::vector<std::uint16_t> bins_;
};

}  // namespace hypotrack
