#include "hypotrack/likelihood/synthetic.hpp"

#include <cmath>
#include <opencv2/imgproc.hpp>
#include <string_view>

#include "hypotrack/observe/colour_bins.hpp"

namespace hypotrack {
namespace {

// Clothing colours (BGR) by part name: what a person in a red shirt and jeans looks like.
cv::Vec3f base_colour(std::string_view part) {
  if (part == "head" || part.ends_with("hand")) return {120, 150, 205};    // skin
  if (part == "torso" || part.ends_with("arm")) return {50, 40, 190};      // red shirt
  if (part.ends_with("foot")) return {40, 40, 40};                         // dark shoes
  return {140, 90, 40};                                                    // blue trousers (pelvis, legs)
}

}  // namespace

SyntheticFrames render_synthetic_frames(Renderer& renderer, const Skeleton& skeleton, const BodyModel& body,
                                        std::span<const double> frame, std::span<const Camera> views,
                                        const SyntheticOptions& options) {
  BatchResult result;
  renderer.render(label_request(skeleton, body, frame, views), result);

  SyntheticFrames out;
  cv::RNG rng(options.seed);
  for (std::size_t v = 0; v < views.size(); ++v) {
    const int w = views[v].width, h = views[v].height;
    // Background: smooth greenish-grey blobs, so it has texture and edges of its own.
    cv::Mat small(std::max(2, h / 16), std::max(2, w / 16), CV_8UC3);
    rng.fill(small, cv::RNG::UNIFORM, cv::Scalar(60, 90, 70), cv::Scalar(160, 170, 150));
    cv::Mat background;
    cv::resize(small, background, {w, h}, 0, 0, cv::INTER_CUBIC);
    cv::Mat labels(h, w, CV_32S, const_cast<std::uint32_t*>(result.labels.data() + result.image_offsets[v]));
    cv::Mat image = background.clone();
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const auto label = static_cast<std::uint32_t>(labels.at<int>(y, x));
        if (label == kBackgroundLabel) continue;
        const Part& part = body.parts[label_part(label)];
        const int region = label_region(label), T = part.grid.theta_divisions;
        const int side = part.grid.l_divisions * T;
        cv::Vec3f c = base_colour(part.name);
        if (region < side) {
          const int l = region / T, theta = region % T;
          c *= static_cast<float>(0.75 + 0.25 * std::cos(2.0 * CV_PI * (theta + 0.5) / T));   // shading round the part
          if (part.name == "torso" && l == part.grid.l_divisions / 2) c = {200, 200, 200};     // a white stripe
        }
        image.at<cv::Vec3b>(y, x) = cv::Vec3b(cv::saturate_cast<std::uint8_t>(c[0]), cv::saturate_cast<std::uint8_t>(c[1]),
                                              cv::saturate_cast<std::uint8_t>(c[2]));
      }
    cv::Mat noise(h, w, CV_16SC3);
    const auto add_noise = [&](cv::Mat& m) {
      rng.fill(noise, cv::RNG::NORMAL, cv::Scalar::all(0), cv::Scalar::all(options.noise_sigma));
      cv::Mat wide;
      m.convertTo(wide, CV_16SC3);
      wide += noise;
      wide.convertTo(m, CV_8UC3);
    };
    // The empty scene seen a few times, so the background model learns the noise.
    std::vector<cv::Mat> empty(6);
    for (cv::Mat& e : empty) {
      e = background.clone();
      add_noise(e);
    }
    add_noise(image);
    out.backgrounds.push_back(empty[0]);
    out.empty_frames.push_back(std::move(empty));
    out.images.push_back(image);
    out.labels.push_back(labels.clone());
  }
  out.bins.resize(views.size());
  out.foreground.resize(views.size());
  out.edge_distance.resize(views.size());
  for (std::size_t v = 0; v < views.size(); ++v) {
    colour_bin_image(out.images[v], out.bins[v]);
    BackgroundModel model(options.background);
    model.initialise(out.empty_frames[v], BackgroundInit::Mean);
    cv::Mat mask, edges;
    model.apply(out.images[v], out.foreground[v], mask, 0.0);
    EdgeExtractor extractor(options.edges);
    extractor.apply(out.images[v], edges, out.edge_distance[v]);
  }
  for (std::size_t v = 0; v < views.size(); ++v) {
    ViewObservation obs;
    obs.width = views[v].width;
    obs.height = views[v].height;
    obs.bins = out.bins[v];
    obs.foreground = {out.foreground[v].ptr<std::uint8_t>(), out.foreground[v].total()};
    obs.edge_distance = {out.edge_distance[v].ptr<std::uint8_t>(), out.edge_distance[v].total()};
    out.observations.push_back(obs);
  }
  return out;
}

}  // namespace hypotrack
