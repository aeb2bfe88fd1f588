#pragma once
// Per-pixel Gaussian background model in chromaticity–intensity space (Roberts §3.2.3, after
// McKenna et al.): each pixel keeps a mean and a (diagonal) covariance of (r, g, I), with
// r = R/(R+G+B), g = G/(R+G+B), I = (R+G+B)/3, updated recursively where the pixel is background.
// Shaped like cv::BackgroundSubtractor: one object per view, fed frame by frame.
#include <array>
#include <cstdint>
#include <opencv2/core.hpp>
#include <span>
#include <vector>

namespace hypotrack {

struct BackgroundOptions {
  double learning_rate = 0.02;   // α of the recursive update μ += α(x − μ), σ² += α((x − μ)² − σ²)
  double threshold = 3.5;        // Mahalanobis distance at which p_f = 0.5 and the mask turns on
  double softness = 0.3;         // width of the logistic p_f = 1 / (1 + exp(−(d − threshold)/softness))
  double min_chroma_sigma = 0.01;    // floors on σ, so a perfectly still pixel does not flag noise
  double min_intensity_sigma = 3.0;  // (intensity in 0..255 units)
  bool shadow_robust = false;    // where intensity drops (ratio in [shadow_ratio, 1]) use chromaticity only
  double shadow_ratio = 0.5;     // the darkest intensity ratio I/μ_I still taken for a shadow
  void validate() const;         // throws Error naming the bad field
};

enum class BackgroundInit { Mean, Median };   // leading empty frames: mean/variance; person in view: temporal median

class BackgroundModel {
public:
  explicit BackgroundModel(const BackgroundOptions& options = {});
  static constexpr float kUnknownVariance = -1.0f;
  // With person masks, a pixel's scene is its median over the frames that show it uncovered, and
  // 3 such frames are enough: requiring a third of the frames instead left the limbs' sweep of a
  // dancer who moves little unknown, and tracks lost much of their accuracy (docs/init.md).
  static constexpr int kMinFramesSeen = 3;
  const BackgroundOptions& options() const { return options_; }
  bool initialised() const { return !mean_.empty(); }
  cv::Size size() const { return mean_.size(); }

  // From frames of one size (BGR 8-bit): Mean takes mean and variance of empty background frames;
  // Median takes the per-pixel temporal median (robust to a person who is always in view) and the
  // median absolute deviation for σ. `person` (Median only; empty, or one CV_8U mask per frame,
  // non-zero where the person may be) leaves those pixels out: each pixel's median is over the
  // frames where it is not the person, where at least kMinFramesSeen are; a pixel that fewer
  // frames show uncovered is unknown: p_f ½ (the cues learn nothing from it) and never updated
  // (stored as variance kUnknownVariance). Throws Error for no frames or mixed sizes.
  void initialise(std::span<const cv::Mat> frames, BackgroundInit mode, std::span<const cv::Mat> person = {});
  // p_f (CV_8U, foreground probability × 255) and mask (CV_8U, 0/255) of one frame; then updates
  // the model where mask is 0 with `learning_rate` (< 0: options().learning_rate; 0: no update).
  // Initialises from this frame when not initialised. Throws Error on a size or type mismatch.
  void apply(const cv::Mat& bgr, cv::Mat& probability, cv::Mat& mask, double learning_rate = -1.0);
  // Squared Mahalanobis distance per pixel (CV_32F) of a frame against the model, no update.
  void distance2(const cv::Mat& bgr, cv::Mat& out) const;
  cv::Mat background_image() const;   // the mean as BGR 8-bit
  cv::Mat unknown_mask() const;       // CV_8U, 255 where the pixel is unknown (initialise's `person`)
  std::size_t memory_bytes() const;   // the model and its scratch images

  // State for checkpoints: the whole model under `name`.
  void write(cv::FileStorage& fs, const std::string& name) const;
  void read(const cv::FileNode& node);   // throws Error when the node does not hold a model
  // The same state as raw bytes, for checkpoints: a 16-byte header ("HTBG", format version,
  // width, height; little-endian) and the mean and variance as float32 arrays. Exact, a third
  // the size of the text and a memcpy to write. from_bytes throws Error for a wrong header or size.
  std::vector<std::uint8_t> to_bytes() const;
  void from_bytes(std::span<const std::uint8_t> bytes);
  // to_bytes() without the copy: the header here, the mean and variance where the model keeps
  // them (valid until the model next changes), so a checkpoint is written straight from them.
  struct ByteParts {
    std::array<std::uint32_t, 4> header;
    std::span<const std::uint8_t> mean, var;
    // What to_bytes() holds, in order; the first views `header`, so the struct must stay put.
    std::array<std::span<const std::uint8_t>, 3> spans() const {
      return {std::span(reinterpret_cast<const std::uint8_t*>(header.data()), sizeof(header)), mean, var};
    }
  };
  ByteParts byte_parts() const;

  // (r, g, I) as CV_32FC3 of a BGR 8-bit frame (black: r = g = 1/3).
  static void features(const cv::Mat& bgr, cv::Mat& out);

private:
  BackgroundOptions options_;
  cv::Mat mean_;       // CV_32FC3 (r, g, I)
  cv::Mat inv_var_;    // CV_32FC3: 1 / σ² per component (floored σ)
  cv::Mat var_;        // CV_32FC3: σ² as learned
  // p_f × 255 as a function of the squared distance, tabulated: the logistic costs an exp per pixel.
  static constexpr int kLutSize = 4096;
  std::array<std::uint8_t, kLutSize> lut_{};
};

// IoU of two 0/255 masks after a 3×3 morphological opening each (isolated noise pixels are not
// objects); −1 when their union has fewer than `min_union` pixels (nothing to compare).
double mask_iou(const cv::Mat& a, const cv::Mat& b, int min_union = 200);

}  // namespace hypotrack
