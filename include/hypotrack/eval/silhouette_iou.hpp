#pragma once
// Accuracy without ground truth: the IoU of a tracked model's silhouette with a foreground that
// owes nothing to the tracker's own background model (observe/background.hpp): OpenCV's MOG2 or
// a plain temporal median. For real clips such as Pose2Sim's, where no true pose exists.
#include <filesystem>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace hypotrack {

struct SilhouetteIouOptions {
  std::string method = "median";   // median | mog2
  cv::Size work_size{0, 0};        // {0, 0}: `scale` × the calibrated size
  double scale = 0.25;
  int median_frames = 50;          // median: frames spread over the clip (all when fewer)
  double median_threshold = 30.0;  // median: largest |frame − median| over B, G, R counted as foreground
  int mog2_history = 500;          // mog2: cv::createBackgroundSubtractorMOG2(history, var_threshold, no shadows)
  double mog2_var_threshold = 16.0;
  int open_px = 3;                 // morphological opening of the foreground (square, pixels; 0: none)
  bool keep_touching = true;       // keep only the foreground components that touch the model (drops bystanders)
  void validate() const;           // throws Error naming the field
};

// The independent foreground (0/255, CV_8U) of one view's frames (working-size BGR, in order).
// mog2 runs online from the first frame with its default learning rate (cold, as OpenCV users run it:
// a person in view from the start is learned into the background until they move). A two-pass use
// (learn the whole clip, then apply at rate 0) was tried and dropped: it learns anyone present in
// more than about a tenth of the frames as background (synthetic walker: IoU 0.08-0.57 against 0.98).
std::vector<cv::Mat> independent_foreground(const std::vector<cv::Mat>& frames, const SilhouetteIouOptions& options);

// IoU of a model mask (non-zero = model) with a foreground mask (non-zero = foreground). With
// `keep_touching`, foreground components (8-connected) without a model pixel are ignored.
// An empty union gives 1 (nothing to disagree on).
double mask_iou_with_model(const cv::Mat& model, const cv::Mat& foreground, bool keep_touching);

// The picture of one comparison: white both, green model only, magenta foreground only, over a
// darkened frame (ignored foreground components in grey).
cv::Mat iou_picture(const cv::Mat& frame, const cv::Mat& model, const cv::Mat& foreground, bool keep_touching);

struct SilhouetteIouReport {
  std::vector<int> frames;                  // video frame numbers (frames.jsonl)
  std::vector<std::string> views;           // camera names
  std::vector<std::vector<double>> iou;     // [view][frame]
  std::vector<double> min, mean;            // per view
  double overall_min = 0, overall_mean = 0;
  int below_threshold = 0;                  // (view, frame) pairs under `threshold`
  double threshold = 0.7;
  cv::Size work_size;
  std::string body;                         // the mapping rendered: "built-in" or its file
  bool fitted_shape = false;                // with the track's fitted shape (summary.json's shape_fit)
};

// A `hypotrack track` output folder (motion.bvh, frames.jsonl) against its videos and calibration.
// The videos are those of the cameras the track used (summary.json's "cameras", all the
// calibration's when it has none), in that order.
// The model is the body the track scored with: the mapping `body` (empty: summary.json's "body",
// else the skeleton family's built-in one) with summary.json's fitted shape, when the track had
// one (track --fit-shape), applied to its parts. With `pictures` non-empty,
// writes pictures/cam<K>/NNNNNN.png there. Errors name the file.
SilhouetteIouReport evaluate_silhouette_iou(const std::filesystem::path& track_dir,
                                            const std::vector<std::filesystem::path>& videos,
                                            const std::filesystem::path& calib, const std::filesystem::path& body,
                                            const SilhouetteIouOptions& options, double threshold = 0.7,
                                            const std::filesystem::path& pictures = {});

}  // namespace hypotrack
