#pragma once
// The learned 2D keypoint detector: MoveNet SinglePose (Thunder 256×256 or Lightning 192×192) on
// the TensorFlow.js WASM backend, run by one Node.js process (keypoints/movenet.js) that frames
// are streamed to over a pipe. MoveNet sees one square crop centred on the person and finds the
// one person in it; the crop logic here decides which person that is (docs/keypoints.md).
#include <filesystem>
#include <memory>
#include <opencv2/core/mat.hpp>
#include <optional>
#include <span>
#include <string_view>
#include <vector>

#include "hypotrack/keypoints/keypoints.hpp"

namespace hypotrack {

class ChildProcess;   // src/keypoints/detector_process.hpp

enum class MovenetModel { Thunder, Lightning };
// "thunder" or "lightning"; anything else is an Error naming --model.
MovenetModel parse_movenet_model(std::string_view name);
std::string_view movenet_model_name(MovenetModel model);
int movenet_input_size(MovenetModel model);   // 256 or 192

// A square of input-image pixels: pixel (x, y) up to (x + size - 1, y + size - 1). It may reach
// past the image; what lies outside is black padding.
struct CropSquare {
  int x = 0, y = 0, size = 0;
  bool operator==(const CropSquare&) const = default;
};

// The whole image padded to a square about its centre.
CropSquare whole_image_crop(cv::Size image);
// A square about the largest 8-connected blob of a foreground mask (CV_8U, non-zero =
// foreground, the image's size) with a margin; nullopt when the mask is empty.
std::optional<CropSquare> crop_from_mask(const cv::Mat& mask);
// MoveNet's own crop from a person's keypoints: centred on the hips, half a side of 1.9 times the
// torso's extent or 1.2 times the body's (keypoints above `kCropMinConfidence`), whichever is
// larger, and no larger than the image needs; the whole image (whole_image_crop) where that
// square would be wider than the image's longer side. nullopt when the torso (a hip and a
// shoulder) is not confident.
constexpr float kCropMinConfidence = 0.2f;
std::optional<CropSquare> crop_from_keypoints(const KeypointSet& keypoints, cv::Size image);
// Where to look for a person with no hint (init): the whole image padded to a square, and the
// squares of the image's shorter side at the start, middle and end of its longer one. A
// single-person model shown the whole image takes whoever stands out most (a bystander, a sign);
// one of the squares holds the person larger than everything else there.
std::vector<CropSquare> search_crops(cv::Size image);
// The same person found twice: at least 5 keypoints confident in both (above kCropMinConfidence),
// whose median distance is within a tenth of the larger one's extent (its longer side).
bool same_person(const KeypointSet& a, const KeypointSet& b);

struct DetectorOptions {
  MovenetModel model = MovenetModel::Thunder;
  double timeout_s = 120.0;   // for Node to load the model, and for each answer after
  // Node processes, each inferring on one core (TensorFlow.js's WASM backend has no threads in
  // Node), so a frame's views are detected in parallel; 0: one per core, at most kMaxDetectorProcesses
  // and at most `views`.
  int processes = 0;
  int views = 0;   // how many images are handed over at once (a clip's views); 0: not known
};
constexpr int kMaxDetectorProcesses = 8;

// Where movenet.js, package.json and node_modules are: $HYPOTRACK_KEYPOINTS if set, else the
// source tree's keypoints/ when it exists (a build tree), else the installed share/hypotrack/keypoints.
std::filesystem::path keypoints_package_dir();

class KeypointDetector {
public:
  // Starts Node with the model. Errors (one line each): no 'node' on PATH, the npm packages or
  // the weights missing (both say to run `bash scripts/setup.sh`), Node failing to load the model
  // (its last stderr line), no ready answer within the timeout.
  explicit KeypointDetector(DetectorOptions options = {});
  ~KeypointDetector();
  KeypointDetector(const KeypointDetector&) = delete;
  KeypointDetector& operator=(const KeypointDetector&) = delete;

  MovenetModel model() const { return options_.model; }

  int processes() const { return static_cast<int>(workers_.size()); }

  // The person in `crop` of a BGR image: one inference, keypoints in the image's pixels.
  KeypointSet infer(const cv::Mat& bgr, const CropSquare& crop);
  // The same for several images at once, spread over the processes: one inference each.
  std::vector<KeypointSet> infer(std::span<const cv::Mat> bgr, std::span<const CropSquare> crops);
  // The person in a BGR image. With a crop (e.g. the tracker's projected prediction, or the
  // previous frame's keypoints): one inference in it. Without: a first pass in the square about
  // the foreground's largest blob (when `foreground` is given and not empty) or the whole image,
  // then one more in the crop about its keypoints (crop_from_keypoints) where that is another.
  KeypointSet detect(const cv::Mat& bgr, const std::optional<CropSquare>& crop = std::nullopt,
                     const cv::Mat& foreground = {});
  // The same for several images at once (e.g. a frame's views), in parallel; `foregrounds`
  // empty or one per image.
  std::vector<KeypointSet> detect(std::span<const cv::Mat> bgr, std::span<const std::optional<CropSquare>> crops,
                                  std::span<const cv::Mat> foregrounds = {});

  // Every person MoveNet finds in each image with no hint: one inference in each of the
  // search_crops, one more in the crop about each find's keypoints (crop_from_keypoints), and
  // the finds of one person (same_person) kept once, the more confident; in the order of the
  // crops, so the whole image's find comes first. The images are detected together (in
  // parallel). init chooses among them the person the views agree on (choose_people).
  std::vector<std::vector<KeypointSet>> candidates(std::span<const cv::Mat> bgr);

  int inferences() const { return inferences_; }
  double inference_ms() const { return inference_ms_; }   // wall time of all inferences so far

private:
  struct Worker {
    std::unique_ptr<ChildProcess> process;
    cv::Mat input;   // the model's input, reused frame to frame
  };
  void send(Worker& worker, const cv::Mat& bgr, const CropSquare& crop);
  // MoveNet's own crop loop, once: for each image marked in `refine`, one more inference in the
  // crop about its find's keypoints where that is not the crop it was found in.
  void refine_once(std::span<const cv::Mat> bgr, std::span<const CropSquare> crops, const std::vector<bool>& refine,
                   std::vector<KeypointSet>& found);
  KeypointSet receive(Worker& worker, const CropSquare& crop);

  DetectorOptions options_;
  std::vector<Worker> workers_;
  int input_size_ = 0;
  int inferences_ = 0;
  double inference_ms_ = 0.0;
};

// The views of a clip, each followed on its own: each frame's crop comes from the previous
// frame's keypoints (one inference per view and frame in steady state), so the detector stays on
// the person it started on; where they give no crop, the next frame starts again as detect()
// without a crop does. A frame's views are detected together (in parallel).
class KeypointFollower {
public:
  // `starts`: one per view, its first frame's crop (e.g. about the person to follow); none:
  // detect() finds one.
  KeypointFollower(KeypointDetector& detector, std::vector<std::optional<CropSquare>> starts)
      : detector_(&detector), crops_(std::move(starts)) {}
  // One frame of every view (and, optionally, each view's foreground mask), detected together.
  // An empty frame is a view without one this time (a run of frames that has ended): nothing
  // is detected there (an empty KeypointSet) and its crop stays.
  std::vector<KeypointSet> next(std::span<const cv::Mat> frames, std::span<const cv::Mat> foregrounds = {});

private:
  KeypointDetector* detector_;
  std::vector<std::optional<CropSquare>> crops_;
};

// Where the person these keypoints are of may be in an image of `size` (CV_8U, 255 there): the
// body drawn from the keypoints above kCropMinConfidence (thick limbs, the torso's polygon, a
// head disc, the feet), widened by 3 % of the person's height for the detector's error; all 0
// with fewer than 5 such keypoints.
cv::Mat person_mask(const KeypointSet& keypoints, cv::Size size);

// The COCO skeleton drawn: a line for each limb and a dot on each keypoint above `min_confidence`.
void draw_keypoints(cv::Mat& bgr, const KeypointSet& keypoints, float min_confidence = kCropMinConfidence);

}  // namespace hypotrack
