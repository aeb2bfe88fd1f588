// The silhouette IoU check: the mask arithmetic on hand-made masks, both independent foregrounds
// against the known silhouettes of a synthetic sequence, and the whole evaluation (the true poses
// agree, a shifted track does not).
#include "hypotrack/eval/silhouette_iou.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <opencv2/imgproc.hpp>

#include "../track/synthetic_sequence.hpp"
#include "hypotrack/likelihood/synthetic.hpp"
#include "hypotrack/render/framing.hpp"
#include "hypotrack/util/error.hpp"

namespace hypotrack {
namespace {

std::filesystem::path data_body_file() { return std::filesystem::path(HYPOTRACK_DATA_DIR) / "body" / "3dsmax.yaml"; }

TEST(SilhouetteIou, MaskArithmetic) {
  cv::Mat model = cv::Mat::zeros(40, 60, CV_8U), fg = cv::Mat::zeros(40, 60, CV_8U);
  model(cv::Rect(10, 10, 10, 20)).setTo(1);   // 200 pixels
  fg(cv::Rect(15, 10, 10, 20)).setTo(255);     // 200 pixels, 100 shared
  fg(cv::Rect(40, 5, 10, 10)).setTo(255);      // a bystander, 100 pixels, apart from the model
  EXPECT_DOUBLE_EQ(mask_iou_with_model(model, fg, true), 100.0 / 300.0);
  EXPECT_DOUBLE_EQ(mask_iou_with_model(model, fg, false), 100.0 / 400.0);
  EXPECT_DOUBLE_EQ(mask_iou_with_model(cv::Mat::zeros(40, 60, CV_8U), cv::Mat::zeros(40, 60, CV_8U), true), 1.0);
  EXPECT_THROW(mask_iou_with_model(model, cv::Mat::zeros(10, 10, CV_8U), true), Error);
  const cv::Mat picture = iou_picture(cv::Mat(40, 60, CV_8UC3, cv::Scalar(100, 100, 100)), model, fg, true);
  EXPECT_EQ(picture.at<cv::Vec3b>(15, 17), cv::Vec3b(255, 255, 255));   // both
  EXPECT_EQ(picture.at<cv::Vec3b>(15, 12), cv::Vec3b(0, 255, 0));       // model only
  EXPECT_EQ(picture.at<cv::Vec3b>(15, 22), cv::Vec3b(255, 0, 255));     // foreground only
  EXPECT_EQ(picture.at<cv::Vec3b>(8, 45), cv::Vec3b(128, 128, 128));    // ignored bystander
}

TEST(SilhouetteIou, OptionsAreValidated) {
  SilhouetteIouOptions o;
  o.method = "ours";
  EXPECT_THROW(o.validate(), Error);
  o = {};
  o.median_frames = 0;
  EXPECT_THROW(o.validate(), Error);
  o = {};
  o.scale = 0;
  EXPECT_THROW(o.validate(), Error);
}

// Both foregrounds recover the rendered silhouettes of a synthetic walk (40 empty frames first, then
// the walker), judged against the renderer's own labels (measured 0.97-0.99 for both). With only 12
// empty frames MOG2's fast early learning rate takes the slowly moving walker into its background
// (0.31-0.50 from the third frame on), which is why the Pose2Sim figures lead with the median.
TEST(SilhouetteIou, IndependentForegroundsFindTheSyntheticWalker) {
  const BvhFile walk = read_bvh(std::filesystem::path(HYPOTRACK_DATA_DIR) / "mocap" / "cmu_131_01_start_walk_stop.bvh");
  const BodyModel body = build_body_model(walk.skeleton);
  const Camera camera = front_camera(walk.skeleton, body, walk.motion.frame(700), 160, 120, 0.7, 4.0, 0.4);
  RendererOptions ro;
  ro.backend = "embree";
  const auto renderer = make_renderer(ro);
  std::vector<cv::Mat> frames, truth;
  for (int f = 0; f < 8; ++f) {
    const SyntheticFrames s = render_synthetic_frames(*renderer, walk.skeleton, body, walk.motion.frame(700 + 8 * f),
                                                      std::span<const Camera>(&camera, 1));
    if (f == 0)
      for (int k = 0; k < 40; ++k) frames.push_back(s.empty_frames[0][static_cast<std::size_t>(k) % s.empty_frames[0].size()]);
    frames.push_back(s.images[0]);
    truth.push_back(s.labels[0] != 0);
  }
  for (const std::string method : {"median", "mog2"}) {
    SilhouetteIouOptions o;
    o.method = method;
    const std::vector<cv::Mat> fg = independent_foreground(frames, o);
    ASSERT_EQ(fg.size(), frames.size());
    // MOG2 calls all of its first frame foreground (it has no model yet); every later empty frame is clean.
    if (method == "mog2") {
      EXPECT_EQ(cv::countNonZero(fg[0]), 160 * 120);
    }
    for (std::size_t k = method == "mog2" ? 1 : 0; k < 40; ++k)
      EXPECT_LT(cv::countNonZero(fg[k]), 20) << method << " empty frame " << k;
    for (std::size_t f = 0; f < truth.size(); ++f) {
      const double iou = mask_iou_with_model(truth[f], fg[40 + f], false);
      EXPECT_GT(iou, 0.8) << method << " frame " << f;
      std::cout << method << " frame " << f << " IoU " << iou << "\n";
    }
  }
}

// The whole evaluation on a track folder made of the true poses, and of the poses shifted 0.3 m.
TEST(SilhouetteIou, TruePosesAgreeAndShiftedOnesDoNot) {
  const auto dir = std::filesystem::temp_directory_path() / ("hypotrack_silhouette_iou_" + std::to_string(::getpid()));
  const auto seq = track_test::make_synthetic_sequence(dir / "seq", 2, 4);
  const auto write_track = [&](const std::filesystem::path& out, double shift) {
    std::filesystem::create_directories(out);
    BvhFile motion = read_bvh(seq.truth);
    std::ofstream jsonl(out / "frames.jsonl");
    for (int k = 0; k < motion.motion.frame_count; ++k) {
      motion.motion.values[static_cast<std::size_t>(k * motion.skeleton.channel_count)] += shift / motion.skeleton.units.scale;
      jsonl << nlohmann::json{{"frame", seq.empty_frames + k}}.dump() << "\n";
    }
    write_bvh(out / "motion.bvh", motion);
  };
  write_track(dir / "true", 0.0);
  write_track(dir / "shifted", 0.3);
  SilhouetteIouOptions o;
  o.scale = 1.0;
  const auto good = evaluate_silhouette_iou(dir / "true", seq.videos, seq.calib, {}, o, 0.7, dir / "pictures");
  const auto bad = evaluate_silhouette_iou(dir / "shifted", seq.videos, seq.calib, {}, o);
  ASSERT_EQ(good.iou.size(), 2u);
  ASSERT_EQ(good.frames.size(), 4u);
  EXPECT_EQ(good.frames[0], seq.empty_frames);
  for (std::size_t v = 0; v < 2; ++v) {
    EXPECT_GT(good.min[v], 0.8) << v;
    EXPECT_LT(*std::max_element(bad.iou[v].begin(), bad.iou[v].end()), 0.6) << v;
  }
  EXPECT_EQ(good.below_threshold, 0);
  EXPECT_TRUE(std::filesystem::exists(dir / "pictures" / "cam2" / fmt::format("{:06}.png", seq.empty_frames)));
  // The model is the body the track scored with: a fitted shape in summary.json (a torso twice
  // as wide) lowers the true poses' IoU, and the same torso from a mapping file named by
  // summary.json's "body" (track --body) gives the same; an explicit body overrides it.
  const auto with_summary = [&](const char* name, const nlohmann::json& summary) {
    std::filesystem::copy(dir / "true", dir / name, std::filesystem::copy_options::recursive);
    std::ofstream(dir / name / "summary.json") << summary.dump();
    return dir / name;
  };
  const nlohmann::json wide_torso = {{"torso", {{"radius", {2.0, 2.0}}, {"length", 1.0}, {"shift", {0, 0, 0}}}}};
  const auto fitted = evaluate_silhouette_iou(with_summary("fitted", {{"shape_fit", {{"shape", wide_torso}}}}), seq.videos,
                                              seq.calib, {}, o);
  std::ifstream builtin(data_body_file());
  std::string mapping{std::istreambuf_iterator<char>(builtin), {}};
  mapping.replace(mapping.find("radius0: [0.15, 0.10]"), 21, "radius0: [0.30, 0.20]");
  std::ofstream(dir / "wide.yaml") << mapping;
  const auto mapped = with_summary("mapped", {{"body", (dir / "wide.yaml").string()}, {"shape_fit", nullptr}});
  const auto by_file = evaluate_silhouette_iou(mapped, seq.videos, seq.calib, {}, o);
  const auto overridden = evaluate_silhouette_iou(mapped, seq.videos, seq.calib, data_body_file(), o);
  EXPECT_TRUE(fitted.fitted_shape);
  EXPECT_EQ(fitted.body, "built-in");
  EXPECT_FALSE(by_file.fitted_shape);
  EXPECT_EQ(by_file.body, (dir / "wide.yaml").string());
  for (std::size_t v = 0; v < 2; ++v) {
    EXPECT_LT(fitted.mean[v], good.mean[v] - 0.03) << v << ": " << fitted.mean[v] << " against " << good.mean[v];
    EXPECT_NEAR(by_file.mean[v], fitted.mean[v], 0.005) << v;
    EXPECT_DOUBLE_EQ(overridden.mean[v], good.mean[v]) << v;
  }
  // A track folder without its files.
  EXPECT_THROW(evaluate_silhouette_iou(dir / "missing", seq.videos, seq.calib, {}, o), Error);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace hypotrack
