#include "hypotrack/render/workload.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "hypotrack/observe/colour_bins.hpp"
#include "hypotrack/render/framing.hpp"
#include "hypotrack/util/error.hpp"
#include "hypotrack/util/paths.hpp"
#include "hypotrack/util/text_file.hpp"

namespace hypotrack {
namespace {

// Foreground probabilities of the synthetic observation: confident inside the true silhouette,
// low outside, softened at the outline as a background model's output would be.
constexpr std::uint8_t kForegroundInside = 235;
constexpr std::uint8_t kForegroundOutside = 20;

}  // namespace

void WorkloadOptions::validate() const {
  if (width < 8 || height < 8 || width > 8192 || height > 8192)
    throw Error("workload: image size must be between 8 and 8192 pixels per side");
  if (views < 1 || views > 64) throw Error("workload: views must be between 1 and 64");
  if (hypotheses < 1) throw Error("workload: the batch needs at least one hypothesis");
  if (!(sigma_deg >= 0) || !(sigma_m >= 0)) throw Error("workload: perturbations must be non-negative");
  if (!(fill > 0 && fill <= 1)) throw Error("workload: fill must be in (0, 1]");
  if (!(distance_m > 0.5)) throw Error("workload: camera distance must exceed 0.5 m");
}

std::filesystem::path default_motion_path() { return data_dir() / "mocap" / "cmu_131_01_start_walk_stop.bvh"; }
std::filesystem::path default_frame_image_path() { return data_dir() / "frames" / "pose2sim_cam01_f030.jpg"; }

RegionGroups benchmark_groups(const BodyModel& body) {
  static constexpr std::string_view kSplit[] = {"torso", "left_upper_arm", "right_upper_arm", "left_upper_leg",
                                                "right_upper_leg"};
  RegionGroups groups;
  groups.group_of.assign(static_cast<std::size_t>(body.atomic_region_count()), kNoGroup);
  std::uint16_t next = 0;
  for (int p = 0; p < static_cast<int>(body.parts.size()); ++p) {
    const Part& part = body.parts[p];
    const bool split = std::find(std::begin(kSplit), std::end(kSplit), part.name) != std::end(kSplit) &&
                       part.grid.l_divisions >= 2;
    const int l_div = part.grid.l_divisions, t_div = part.grid.theta_divisions;
    const std::uint16_t lower = next++;
    const std::uint16_t upper = split ? next++ : lower;
    for (int r = 0; r < region_count(part); ++r) {
      bool in_upper;
      if (r < l_div * t_div) in_upper = (r / t_div) >= l_div / 2;
      else in_upper = r == l_div * t_div + 1;  // the cap at z = length
      groups.group_of[static_cast<std::size_t>(body.region_base(p) + r)] = in_upper ? upper : lower;
    }
  }
  groups.group_count = next;
  return groups;
}

Workload::Workload(const BvhFile& bvh, const BodyModel& body, const WorkloadOptions& options, Renderer& reference)
    : bvh_(&bvh), body_(&body), options_(options) {
  options_.validate();
  const Skeleton& skeleton = bvh.skeleton;
  if (bvh.motion.frame_count < 1) throw Error("workload: the motion has no frames");
  options_.frame = std::clamp(options_.frame, 0, bvh.motion.frame_count - 1);
  const auto base = bvh.motion.frame(options_.frame);
  const int views = options_.views, width = options_.width, height = options_.height;
  // Views evenly spaced around the body, the first in front of it.
  for (int v = 0; v < views; ++v) {
    cameras_.push_back(front_camera(skeleton, body, base, width, height, options_.fill, options_.distance_m,
                                    2.0 * std::numbers::pi * v / views));
    cameras_.back().name = "view" + std::to_string(v);
  }

  // Hypotheses: every rotation channel offset by a few degrees, the root moved by centimetres.
  const std::size_t channels = static_cast<std::size_t>(skeleton.channel_count);
  poses_.resize(channels * static_cast<std::size_t>(options_.hypotheses));
  std::mt19937_64 rng(options_.seed);
  std::normal_distribution<double> rotation(0.0, options_.sigma_deg);
  std::normal_distribution<double> translation(0.0, options_.sigma_m / skeleton.units.scale);
  for (int h = 0; h < options_.hypotheses; ++h) {
    double* pose = poses_.data() + channels * static_cast<std::size_t>(h);
    std::copy(base.begin(), base.end(), pose);
    if (h == 0) continue;  // the first hypothesis is the true pose
    for (const Joint& joint : skeleton.joints) {
      for (std::size_t c = 0; c < joint.channels.size(); ++c) {
        const bool root_translation = joint.parent < 0 && !is_rotation(joint.channels[c]);
        if (is_rotation(joint.channels[c])) pose[joint.first_channel + c] += rotation(rng);
        else if (root_translation) pose[joint.first_channel + c] += translation(rng);
      }
    }
  }

  // Observations: the real frame scaled to the view size, its colour bins and edge distances.
  const auto image_path = options_.image.empty() ? default_frame_image_path() : options_.image;
  check_regular_file(image_path, "observation image");   // a FIFO would block the read
  cv::Mat frame_image = cv::imread(image_path.string(), cv::IMREAD_COLOR);
  if (frame_image.empty()) fail_at(image_path, 0, "cannot read the observation image");
  cv::Mat scaled;
  cv::resize(frame_image, scaled, cv::Size(width, height), 0, 0, cv::INTER_AREA);
  cv::Mat grey, edges, distance;
  cv::cvtColor(scaled, grey, cv::COLOR_BGR2GRAY);
  cv::Canny(grey, edges, 60, 140);
  cv::distanceTransform(255 - edges, distance, cv::DIST_L2, 3);
  cv::Mat distance8;
  distance.convertTo(distance8, CV_8U);  // saturates at 255
  const std::vector<std::uint16_t> bins = colour_bin_image(scaled);
  const std::vector<std::uint8_t> edge_pixels(distance8.datastart, distance8.dataend);

  groups_ = benchmark_groups(body);
  // Render the true pose once: its silhouette makes the foreground map, its histograms the
  // reference appearance.
  BatchRequest truth = label_request(skeleton, body, base, cameras_);
  truth.groups = &groups_;
  truth.outputs.histograms = true;
  const std::size_t pixels = static_cast<std::size_t>(width) * height;
  std::vector<std::uint8_t> no_foreground(pixels, 0);
  std::vector<ViewObservation> plain(views);
  for (int v = 0; v < views; ++v) plain[v] = {width, height, bins, no_foreground, edge_pixels};
  truth.observations = plain;
  BatchResult result;
  reference.render(truth, result);

  bins_.assign(views, bins);
  edges_.assign(views, edge_pixels);
  foreground_.resize(views);
  for (int v = 0; v < views; ++v) {
    const std::uint32_t* labels = result.labels.data() + result.image_offsets[result.index(0, v)];
    cv::Mat fg(height, width, CV_8U);
    for (std::size_t i = 0; i < pixels; ++i) fg.data[i] = labels[i] ? kForegroundInside : kForegroundOutside;
    cv::GaussianBlur(fg, fg, cv::Size(5, 5), 1.2);
    foreground_[v].assign(fg.datastart, fg.dataend);
  }
  observations_.resize(views);
  for (int v = 0; v < views; ++v) observations_[v] = {width, height, bins_[v], foreground_[v], edges_[v]};

  // Reference histograms: the true pose's per-group counts over all views, normalised; a group
  // that no view sees gets a uniform histogram.
  const int groups = groups_.group_count;
  reference_.assign(static_cast<std::size_t>(groups) * kColourBins, 0.0f);
  for (int g = 0; g < groups; ++g) {
    std::vector<double> sum(kColourBins, 0.0);
    double total = 0;
    for (int v = 0; v < views; ++v) {
      const std::uint32_t* hist = result.histograms.data() + (result.index(0, v) * groups + g) * kColourBins;
      for (int b = 0; b < kColourBins; ++b) {
        sum[b] += hist[b];
        total += hist[b];
      }
    }
    for (int b = 0; b < kColourBins; ++b)
      reference_[static_cast<std::size_t>(g) * kColourBins + b] =
          static_cast<float>(total > 0 ? sum[b] / total : 1.0 / kColourBins);
  }
}

BatchRequest Workload::request(int hypotheses) const {
  if (hypotheses <= 0 || hypotheses > options_.hypotheses) hypotheses = options_.hypotheses;
  BatchRequest request;
  request.skeleton = &bvh_->skeleton;
  request.body = body_;
  request.hypotheses = hypotheses;
  request.poses = std::span<const double>(poses_).first(static_cast<std::size_t>(hypotheses) * bvh_->skeleton.channel_count);
  request.views = cameras_;
  request.observations = observations_;
  request.groups = &groups_;
  request.reference = reference_;
  return request;
}

}  // namespace hypotrack
