#pragma once
// A realistic batch for benchmarks and backend comparisons: real poses from a motion file,
// perturbed as a coarse-to-fine search would perturb them, cameras around the body framing it
// to ~80% of the image height, and observations taken from a real video frame.
#include <cstdint>
#include <filesystem>
#include <vector>

#include "hypotrack/io/bvh.hpp"
#include "hypotrack/model/body_model.hpp"
#include "hypotrack/render/renderer.hpp"

namespace hypotrack {

struct WorkloadOptions {
  int width = 160;
  int height = 120;
  int views = 1;
  int hypotheses = 1024;
  int frame = 650;               // base frame of the motion (clamped to the file): mid-stride in the sample
  double sigma_deg = 3.0;        // per-channel rotation perturbation (degrees)
  double sigma_m = 0.03;         // root translation perturbation (metres)
  double fill = 0.8;             // fraction of the image height the body fills
  double distance_m = 4.0;       // camera distance from the body centre
  std::uint64_t seed = 1;
  std::filesystem::path image;   // observation colours; empty = data/frames/pose2sim_cam01_f030.jpg

  void validate() const;         // throws Error on nonsense values
};

// Owns everything a BatchRequest points into; request() stays valid while the Workload lives.
class Workload {
public:
  // `reference` renders the unperturbed pose once to build the foreground maps and the
  // reference histograms (the appearance model a tracker would hold).
  Workload(const BvhFile& bvh, const BodyModel& body, const WorkloadOptions& options, Renderer& reference);
  Workload(const Workload&) = delete;  // observations_ point into the other members
  Workload& operator=(const Workload&) = delete;

  // The first `hypotheses` hypotheses of the batch (all when 0); the first is the true pose.
  BatchRequest request(int hypotheses = 0) const;

  const WorkloadOptions& options() const { return options_; }
  const std::vector<Camera>& cameras() const { return cameras_; }

private:
  const BvhFile* bvh_;
  const BodyModel* body_;
  WorkloadOptions options_;
  std::vector<double> poses_;
  std::vector<Camera> cameras_;
  std::vector<std::vector<std::uint16_t>> bins_;
  std::vector<std::vector<std::uint8_t>> foreground_;
  std::vector<std::vector<std::uint8_t>> edges_;
  std::vector<ViewObservation> observations_;
  RegionGroups groups_;
  std::vector<float> reference_;
};

// 20 groups: one per part, with the torso, upper arms and upper legs split into an upper and a
// lower half along l (the size of grouping the split/merge procedure typically ends with).
RegionGroups benchmark_groups(const BodyModel& body);

// The default sample files (under the data folder).
std::filesystem::path default_motion_path();
std::filesystem::path default_frame_image_path();

}  // namespace hypotrack
