// Background model: convergence on a static scene, a moved object, shadows, the median with
// person masks, state round trip,
// and the cross-check against OpenCV's MOG2 on real video.
#include "hypotrack/observe/background.hpp"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>
#include <opencv2/video/background_segm.hpp>
#include <opencv2/videoio.hpp>

#include "hypotrack/util/error.hpp"

namespace hypotrack {
namespace {

cv::Mat textured_scene(int w, int h, std::uint64_t seed) {
  cv::RNG rng(seed);
  cv::Mat small(h / 8, w / 8, CV_8UC3), out;
  rng.fill(small, cv::RNG::UNIFORM, cv::Scalar::all(40), cv::Scalar::all(210));
  cv::resize(small, out, {w, h}, 0, 0, cv::INTER_LINEAR);
  return out;
}

cv::Mat noisy(const cv::Mat& image, cv::RNG& rng, double sigma) {
  cv::Mat noise(image.size(), CV_16SC3), wide, out;
  rng.fill(noise, cv::RNG::NORMAL, cv::Scalar::all(0), cv::Scalar::all(sigma));
  image.convertTo(wide, CV_16SC3);
  wide += noise;
  wide.convertTo(out, CV_8UC3);
  return out;
}

double fraction_on(const cv::Mat& mask) { return static_cast<double>(cv::countNonZero(mask)) / mask.total(); }

TEST(BackgroundModel, ConvergesOnAStaticSceneAndFlagsAMovedObject) {
  const cv::Mat scene = textured_scene(160, 120, 3);
  cv::RNG rng(7);
  BackgroundModel model;
  cv::Mat p, mask;
  // Starting from one frame (σ at its floor), the model learns the noise and the false
  // foreground falls away.
  model.apply(noisy(scene, rng, 2.0), p, mask);
  double first = -1.0, last = -1.0;
  for (int i = 0; i < 60; ++i) {
    model.apply(noisy(scene, rng, 2.0), p, mask);
    if (i == 0) first = fraction_on(mask);
    last = fraction_on(mask);
  }
  EXPECT_LE(last, first);
  EXPECT_LT(last, 0.005);
  // A red square placed in the scene is foreground; the rest stays background.
  cv::Mat moved = scene.clone();
  cv::rectangle(moved, cv::Rect(60, 40, 30, 30), cv::Scalar(20, 20, 230), cv::FILLED);
  model.apply(noisy(moved, rng, 2.0), p, mask);
  EXPECT_GT(fraction_on(mask(cv::Rect(60, 40, 30, 30))), 0.98);
  cv::Mat outside = mask.clone();
  outside(cv::Rect(60, 40, 30, 30)).setTo(0);
  EXPECT_LT(fraction_on(outside), 0.005);
  EXPECT_GT(cv::mean(p(cv::Rect(60, 40, 30, 30)))[0], 240.0);
  // The background image is the scene (up to noise and the 8-bit round trip).
  cv::Mat diff;
  cv::absdiff(model.background_image(), scene, diff);
  EXPECT_LT(cv::mean(diff)[0], 2.0);
}

// apply() fuses distance, p_f, mask and update in one pass: over frames of updates (a moving
// object, a shadow, both distance variants) its mask must stay distance2's threshold exactly.
TEST(BackgroundModel, FusedApplyAgreesWithDistanceAndTheUpdateFormulas) {
  const cv::Mat scene = textured_scene(96, 64, 11);
  cv::RNG rng(13);
  for (const bool robust : {false, true}) {
    BackgroundOptions options;
    options.shadow_robust = robust;
    BackgroundModel model(options);
    std::vector<cv::Mat> start;
    for (int i = 0; i < 5; ++i) start.push_back(noisy(scene, rng, 4.0));
    model.initialise(start, BackgroundInit::Mean);
    for (int i = 0; i < 6; ++i) {
      cv::Mat frame = noisy(scene, rng, 4.0), d2, p, mask;
      cv::rectangle(frame, cv::Rect(10 + 8 * i, 20, 16, 20), cv::Scalar(30, 200, 40), cv::FILLED);
      frame(cv::Rect(60, 0, 30, 20)) *= 0.7;   // a shadow
      model.distance2(frame, d2);
      model.apply(frame, p, mask);
      const cv::Mat expected = d2 > options.threshold * options.threshold;
      EXPECT_EQ(cv::countNonZero(expected != mask), 0) << "robust " << robust << " frame " << i;
    }
  }
}

TEST(BackgroundModel, ShadowRobustOptionIgnoresDarkeningOnly) {
  const cv::Mat scene = textured_scene(80, 60, 5);
  cv::Mat shadowed;
  scene.convertTo(shadowed, CV_8UC3, 0.7);   // same chromaticity, 70% intensity
  const cv::Mat frames[1] = {scene};
  BackgroundOptions plain_options, robust_options;
  robust_options.shadow_robust = true;
  BackgroundModel plain(plain_options), robust(robust_options);
  plain.initialise(frames, BackgroundInit::Mean);
  robust.initialise(frames, BackgroundInit::Mean);
  cv::Mat p, mask;
  plain.apply(shadowed, p, mask, 0.0);
  EXPECT_GT(fraction_on(mask), 0.9);
  robust.apply(shadowed, p, mask, 0.0);
  EXPECT_LT(fraction_on(mask), 0.05);
}

TEST(BackgroundModel, MedianInitialisationIgnoresAPersonWhoMoves) {
  const cv::Mat scene = textured_scene(80, 60, 9);
  std::vector<cv::Mat> frames;
  for (int i = 0; i < 9; ++i) {
    cv::Mat f = scene.clone();
    cv::rectangle(f, cv::Rect(5 + 7 * i, 10, 8, 30), cv::Scalar(200, 30, 30), cv::FILLED);
    frames.push_back(f);
  }
  BackgroundModel model;
  model.initialise(frames, BackgroundInit::Median);
  cv::Mat diff;
  cv::absdiff(model.background_image(), scene, diff);
  EXPECT_LT(cv::mean(diff)[0], 1.0);
}

// A person who stands still, with masks of where they are (as a detector's keypoint hulls give
// them): the plain median keeps them in the background; with the masks, pixels they leave in
// enough frames come out as the scene, and those they never leave are unknown: p_f ½ in every
// frame, never learned.
TEST(BackgroundModel, MasksOfAStandingPersonLeaveTheirPixelsUnknownAndTheRestTheScene) {
  const cv::Mat scene = textured_scene(80, 60, 11);
  const cv::Rect standing(30, 10, 10, 40);   // the body, still in every frame
  // A hand held out in the first 12 of 15 frames (3 show the scene behind it: enough), a knee in
  // the first 13 (2 show it: too few).
  const cv::Rect hand(60, 5, 6, 6), knee(60, 40, 6, 6);
  std::vector<cv::Mat> frames, masks;
  for (int i = 0; i < 15; ++i) {
    cv::Mat f = scene.clone(), m = cv::Mat::zeros(scene.size(), CV_8U);
    cv::rectangle(f, standing, cv::Scalar(200, 30, 30), cv::FILLED);
    for (const auto& [part, frames_in] : {std::pair{hand, 12}, std::pair{knee, 13}})
      if (i < frames_in) {
        cv::rectangle(f, part, cv::Scalar(30, 200, 30), cv::FILLED);
        cv::rectangle(m, part, cv::Scalar(255), cv::FILLED);
      }
    const cv::Rect arm(8 * i, 20, 18, 5);   // an arm that sweeps over the scene, on each pixel in 3 frames at most
    cv::rectangle(f, arm, cv::Scalar(30, 30, 200), cv::FILLED);
    cv::rectangle(m, standing, cv::Scalar(255), cv::FILLED);
    cv::rectangle(m, arm, cv::Scalar(255), cv::FILLED);
    frames.push_back(f);
    masks.push_back(m);
  }
  BackgroundModel plain, masked;
  plain.initialise(frames, BackgroundInit::Median);
  masked.initialise(frames, BackgroundInit::Median, masks);

  const cv::Mat unknown = masked.unknown_mask();
  EXPECT_EQ(cv::countNonZero(unknown(standing)), standing.area());
  EXPECT_EQ(cv::countNonZero(unknown(knee)), knee.area()) << "seen uncovered in 2 frames only";
  EXPECT_EQ(cv::countNonZero(unknown), standing.area() + knee.area()) << "only where the person (almost) never left";
  cv::Mat hand_error;
  cv::absdiff(masked.background_image()(hand), scene(hand), hand_error);
  EXPECT_LT(cv::mean(hand_error)[0], 1.0) << "the scene behind the hand, from the 3 frames that show it";

  // The next frame with the person gone: the plain median calls the body's place foreground;
  // with the masks it is p_f ½ there (unknown), and the arm's sweep is background in both.
  cv::Mat p_plain, p_masked, mask;
  const cv::Mat empty = scene.clone();
  plain.apply(empty, p_plain, mask, 0.0);
  masked.apply(empty, p_masked, mask, 0.5);
  EXPECT_GT(cv::mean(p_plain(standing))[0], 200.0);
  EXPECT_EQ(cv::mean(p_masked(standing))[0], 128.0);
  const cv::Rect swept(0, 20, 28, 5);
  EXPECT_LT(cv::mean(p_masked(swept))[0], 20.0);
  cv::Mat again;
  masked.apply(empty, again, mask, 0.5);   // a fast learning rate learns nothing where it is unknown
  EXPECT_EQ(cv::mean(again(standing))[0], 128.0);
  EXPECT_EQ(cv::countNonZero(masked.unknown_mask()), standing.area() + knee.area());

  // Masks must match the frames.
  EXPECT_THROW(masked.initialise(frames, BackgroundInit::Median, std::span(masks).first(3)), Error);
  EXPECT_THROW(masked.initialise(frames, BackgroundInit::Mean, masks), Error);
}

TEST(BackgroundModel, StateRoundTripsAndBadInputIsRefused) {
  const cv::Mat scene = textured_scene(64, 48, 11);
  BackgroundModel model;
  cv::Mat p, mask;
  model.apply(scene, p, mask);
  cv::FileStorage out(".yml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY);
  model.write(out, "bg");
  const std::string text = out.releaseAndGetString();
  cv::FileStorage in(text, cv::FileStorage::READ | cv::FileStorage::MEMORY);
  BackgroundModel restored;
  restored.read(in["bg"]);
  cv::Mat d_a, d_b;
  model.distance2(scene, d_a);
  restored.distance2(scene, d_b);
  EXPECT_EQ(cv::norm(d_a, d_b, cv::NORM_INF), 0.0);
  EXPECT_THROW(restored.read(in["nothing"]), Error);
  EXPECT_THROW(model.apply(cv::Mat(10, 10, CV_8UC3, cv::Scalar::all(0)), p, mask), Error);   // size mismatch
  EXPECT_THROW(model.apply(cv::Mat(48, 64, CV_8UC1, cv::Scalar::all(0)), p, mask), Error);   // not BGR
  BackgroundOptions bad;
  bad.threshold = -1.0;
  EXPECT_THROW(BackgroundModel{bad}, Error);
}

// p_f is tabulated up to distance 16: a threshold whose logistic is not at 1 there is refused
// (threshold 16 gave p_f = ½ to every distant pixel), and 12 still gives a distant pixel p_f = 1.
TEST(BackgroundModel, ThresholdsStayInsideTheTabulatedRange) {
  BackgroundOptions options;
  options.threshold = 16.0;
  EXPECT_THROW(options.validate(), Error);
  options.threshold = 12.0;
  BackgroundModel model(options);
  const cv::Mat scene = textured_scene(64, 48, 3);
  const cv::Mat leading[1] = {scene};
  model.initialise(leading, BackgroundInit::Mean);
  cv::Mat moved = scene.clone(), p, mask;
  moved(cv::Rect(10, 10, 8, 8)).setTo(cv::Scalar(255, 0, 255));
  model.apply(moved, p, mask, 0.0);
  EXPECT_EQ(p.at<std::uint8_t>(14, 14), 255);
  EXPECT_EQ(mask.at<std::uint8_t>(14, 14), 255);
}

// The checkpoint form: raw float32 mean and variance behind a header, exact, and refused when
// cut, lengthened or of another format.
TEST(BackgroundModel, BinaryStateRoundTripsExactlyAndBadBytesAreRefused) {
  const cv::Mat scene = textured_scene(64, 48, 12);
  BackgroundModel model;
  cv::Mat p, mask;
  model.apply(scene, p, mask);
  model.apply(textured_scene(64, 48, 13), p, mask);   // a learned variance, not only the initial one
  const auto bytes = model.to_bytes();
  ASSERT_EQ(bytes.size(), 16u + 2u * 64u * 48u * 3u * sizeof(float));
  BackgroundModel restored;
  restored.from_bytes(bytes);
  EXPECT_EQ(restored.size(), model.size());
  EXPECT_EQ(restored.to_bytes(), bytes);
  cv::Mat d_a, d_b;
  model.distance2(scene, d_a);
  restored.distance2(scene, d_b);
  EXPECT_EQ(cv::norm(d_a, d_b, cv::NORM_INF), 0.0);
  // The same model as the FileStorage text holds.
  cv::FileStorage out(".yml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY);
  model.write(out, "bg");
  cv::FileStorage in(out.releaseAndGetString(), cv::FileStorage::READ | cv::FileStorage::MEMORY);
  BackgroundModel from_text;
  from_text.read(in["bg"]);
  EXPECT_EQ(from_text.to_bytes(), bytes);
  auto bad = bytes;
  bad.pop_back();
  EXPECT_THROW(restored.from_bytes(bad), Error);
  bad = bytes;
  bad.push_back(0);
  EXPECT_THROW(restored.from_bytes(bad), Error);
  bad = bytes;
  bad[0] ^= 1;
  EXPECT_THROW(restored.from_bytes(bad), Error);
  EXPECT_THROW(restored.from_bytes(std::span<const std::uint8_t>(bytes.data(), 8)), Error);
}

// Our mask against cv::BackgroundSubtractorMOG2 on real pedestrians, frame by frame (both
// opened with a 3x3 kernel). Ours starts from the temporal median of frames 0-59 (every 3rd): a
// model started from one frame keeps the people of that frame as "ghosts", because it updates
// only where it sees background. Frames 60-119 are compared, MOG2 having learned 0-59. Floor
// 0.65; measured 0.77 (docs/observation.md has the whole clip).
TEST(BackgroundModel, AgreesWithMog2OnRealVideo) {
  const std::string path = std::string(HYPOTRACK_SHARED_DATA) + "/video/opencv/vtest.avi";
  cv::VideoCapture capture(path);
  if (!capture.isOpened()) GTEST_SKIP() << "no " << path;
  auto mog2 = cv::createBackgroundSubtractorMOG2(500, 16.0, false);
  std::vector<cv::Mat> frames;
  cv::Mat frame, small;
  for (int i = 0; i < 120 && capture.read(frame); ++i) {
    cv::resize(frame, small, {384, 288}, 0, 0, cv::INTER_AREA);
    frames.push_back(small.clone());
  }
  ASSERT_EQ(frames.size(), 120u);
  std::vector<cv::Mat> leading;
  for (int i = 0; i < 60; i += 3) leading.push_back(frames[i]);
  BackgroundModel ours;
  ours.initialise(leading, BackgroundInit::Median);
  cv::Mat ours_p, ours_mask, theirs;
  double iou_sum = 0.0;
  int scored = 0;
  for (int i = 0; i < 120; ++i) {
    mog2->apply(frames[i], theirs);
    if (i < 60) continue;
    ours.apply(frames[i], ours_p, ours_mask);
    const double iou = mask_iou(ours_mask, theirs);
    if (iou < 0.0) continue;
    iou_sum += iou;
    ++scored;
  }
  ASSERT_GT(scored, 30);
  const double iou = iou_sum / scored;
  RecordProperty("mean_iou", std::to_string(iou));
  EXPECT_GT(iou, 0.65) << "mean IoU " << iou << " over " << scored << " frames";
}

TEST(BackgroundModel, MaskIouOfKnownMasks) {
  cv::Mat a(40, 40, CV_8U, cv::Scalar(0)), b = a.clone();
  a(cv::Rect(0, 0, 20, 20)).setTo(255);
  b(cv::Rect(10, 0, 20, 20)).setTo(255);
  EXPECT_NEAR(mask_iou(a, b, 0), 200.0 / 600.0, 1e-12);
  EXPECT_LT(mask_iou(cv::Mat(40, 40, CV_8U, cv::Scalar(0)), cv::Mat(40, 40, CV_8U, cv::Scalar(0))), 0.0);
}

}  // namespace
}  // namespace hypotrack
