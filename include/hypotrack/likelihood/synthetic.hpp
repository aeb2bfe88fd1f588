#pragma once
// Synthetic frames with known pose, for tests, `hypotrack profile` and docs: the body rendered
// with labels in each view and painted with clothing (shirt on torso and arms with a stripe,
// skin on head and hands, trousers, shoes; shading around each part), over a textured
// background, with seeded noise. The observations go through the real pipeline: colour bins,
// a background model learned from the empty background, edges.
#include <cstdint>
#include <opencv2/core.hpp>
#include <span>
#include <vector>

#include "hypotrack/observe/background.hpp"
#include "hypotrack/observe/edges.hpp"
#include "hypotrack/render/renderer.hpp"

namespace hypotrack {

struct SyntheticOptions {
  std::uint64_t seed = 1;
  double noise_sigma = 3.0;   // per-pixel Gaussian noise, 8-bit units
  BackgroundOptions background;
  EdgeOptions edges;
};

struct SyntheticFrames {
  std::vector<cv::Mat> backgrounds;   // per view, BGR: the empty scene
  std::vector<std::vector<cv::Mat>> empty_frames;   // per view, noisy empty frames the background model learned
  std::vector<cv::Mat> images;        // per view, BGR: the scene with the body
  std::vector<cv::Mat> labels;        // per view, CV_32S label image of the pose
  std::vector<std::vector<std::uint16_t>> bins;
  std::vector<cv::Mat> foreground, edge_distance;   // CV_8U, continuous
  std::vector<ViewObservation> observations;       // spans into the buffers above
};

// Throws Error like Renderer::render for a bad pose or camera.
SyntheticFrames render_synthetic_frames(Renderer& renderer, const Skeleton& skeleton, const BodyModel& body,
                                        std::span<const double> frame, std::span<const Camera> views,
                                        const SyntheticOptions& options = {});

}  // namespace hypotrack
