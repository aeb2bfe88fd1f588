#pragma once
// Edge distance images (Menezes §2.1–2.2): an edge map (Canny or thresholded gradient magnitude),
// its distance transform saturated into 8 bits (ViewObservation::edge_distance), and the moving-edge
// variant: edges that also appear in the frame difference give a second distance image I'_DT, and
// each pixel stores D = min(I_DT, K · I'_DT), so the renderer's edge_sum is Menezes' moving-edge D.
#include <opencv2/core.hpp>

namespace hypotrack {

enum class EdgeMethod { Canny, Gradient };

struct EdgeOptions {
  EdgeMethod method = EdgeMethod::Canny;
  double canny_low = 40.0, canny_high = 120.0;   // hysteresis thresholds on the grey image
  double gradient_threshold = 60.0;               // Gradient: Sobel magnitude above this is an edge
  int saturation = 32;      // distances are clipped here (pixels, ≤ 255): far misses all cost the same
  bool moving = false;      // Menezes §2.2
  double moving_k = 0.5;    // K in min(I_DT, K · I'_DT): < 1 favours moving edges
  int motion_threshold = 15;  // |grey − previous grey| above this marks motion
  int motion_dilate = 2;      // motion mask dilation radius, pixels (edges sit beside the moving blob)
  void validate() const;      // throws Error naming the bad field
};

class EdgeExtractor {
public:
  explicit EdgeExtractor(const EdgeOptions& options = {});
  const EdgeOptions& options() const { return options_; }
  // Edge map (CV_8U 0/255) and saturated distance image (CV_8U) of a BGR frame. The moving
  // variant compares with the previous frame given to this object (none yet: static edges only).
  void apply(const cv::Mat& bgr, cv::Mat& edges, cv::Mat& distance);
  void reset() { previous_.release(); }
  std::size_t memory_bytes() const;   // scratch images

private:
  EdgeOptions options_;
  cv::Mat grey_, previous_, moving_, dist_, dist_moving_;
};

}  // namespace hypotrack
