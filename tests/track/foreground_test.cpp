// The foreground map the tracker scores against, against the true silhouette: the committed walk
// rendered (Embree, labels, clothing colours, noise) at 320×240, through an MP4 file (compression
// halos, chroma subsampling), observed at the tracker's 160×120. The true mask is the label image
// of the same render, area-averaged to 160×120 by foreground_agreement.
#include <gtest/gtest.h>

#include <iostream>

#include "hypotrack/io/calibration.hpp"
#include "hypotrack/io/frames.hpp"
#include "hypotrack/observe/observer.hpp"
#include "hypotrack/util/error.hpp"
#include "synthetic_sequence.hpp"

namespace hypotrack {
namespace {

struct Agreement {
  double soft_iou = 0.0, foreground = 0.0, mask = 0.0;   // means over the person's frames
};

class ForegroundTest : public ::testing::Test {
protected:
  static void SetUpTestSuite() {
    seq_ = track_test::make_synthetic_sequence(std::filesystem::temp_directory_path() / "hypotrack_foreground_test", 1, 3,
                                                320, 240, 700, 4, 6);
    cameras_ = read_calibration(seq_.calib);
    const BvhFile truth = read_bvh(seq_.truth);
    const BodyModel body = build_body_model(truth.skeleton);
    RendererOptions ro;
    ro.backend = "embree";
    const auto renderer = make_renderer(ro);
    for (int f = 0; f < seq_.frames; ++f) {
      const SyntheticFrames s = render_synthetic_frames(*renderer, truth.skeleton, body, truth.motion.frame(f), cameras_);
      masks_.push_back(s.labels[0] != static_cast<int>(kBackgroundLabel));
    }
  }
  static void TearDownTestSuite() { std::filesystem::remove_all(seq_.dir); }

  static Agreement measure(bool at_input, double threshold) {
    ObserverOptions o;
    o.work_size = {160, 120};
    o.foreground_at_input = at_input;
    o.background.threshold = threshold;
    ViewObserver observer(cameras_[0], o);
    MultiViewReader reader({seq_.videos[0]}, FrameRange{});
    std::vector<cv::Mat> frames, empty;
    Agreement sum;
    int index = 0;
    while (reader.read(frames, index)) {
      if (index < seq_.empty_frames) {
        empty.push_back(frames[0].clone());
        if (index + 1 == seq_.empty_frames) observer.initialise_background(empty, BackgroundInit::Mean);
        continue;
      }
      observer.observe(frames[0]);
      const MaskAgreement a = foreground_agreement(observer.foreground(), masks_[static_cast<std::size_t>(index - seq_.empty_frames)]);
      sum.soft_iou += a.soft_iou / seq_.frames;
      sum.foreground += a.foreground_sum / seq_.frames;
      sum.mask += a.mask_sum / seq_.frames;
    }
    std::cout << fmt::format("foreground at the {} size, threshold {}: soft IoU {:.3f}, foreground {:.1f} px, mask {:.1f} px\n",
                             at_input ? "input" : "working", threshold, sum.soft_iou, sum.foreground, sum.mask);
    return sum;
  }

  static track_test::SyntheticSequence seq_;
  static std::vector<Camera> cameras_;
  static std::vector<cv::Mat> masks_;
};

track_test::SyntheticSequence ForegroundTest::seq_;
std::vector<Camera> ForegroundTest::cameras_;
std::vector<cv::Mat> ForegroundTest::masks_;

// The MP4's halo around the person reads as foreground at the background model's default
// threshold 3.5: the map is wider than the person. At 9 it is within 3 % of the mask, and p_f at the
// input size beats p_f from the downscaled frame (measured: soft IoU 0.967 against 0.920 at 3.5 and
// 0.940 at the working size; foreground 1137 px, mask 1126 px).
TEST_F(ForegroundTest, MatchesTheTrueSilhouetteAtThreshold9) {
  const Agreement tuned = measure(true, 9.0), loose = measure(true, 3.5), work = measure(false, 9.0);
  EXPECT_GT(tuned.soft_iou, 0.95);
  EXPECT_GT(tuned.soft_iou, loose.soft_iou + 0.03);
  EXPECT_GT(tuned.soft_iou, work.soft_iou + 0.015);
  EXPECT_LT(std::abs(tuned.foreground - tuned.mask), 0.03 * tuned.mask);
  EXPECT_GT(loose.foreground, tuned.foreground + 0.05 * tuned.mask);
}

TEST(ForegroundAgreement, IsTheSoftJaccardOfTheAreaAveragedMask) {
  cv::Mat mask(4, 4, CV_8U, cv::Scalar(0));
  mask(cv::Rect(0, 0, 3, 4)).setTo(255);   // 12 of 16 pixels; at 2×2: columns 1 and ½
  cv::Mat fg(2, 2, CV_8U, cv::Scalar(255));
  const MaskAgreement a = foreground_agreement(fg, mask);
  EXPECT_NEAR(a.mask_sum, 3.0, 1e-6);
  EXPECT_NEAR(a.foreground_sum, 4.0, 1e-6);
  EXPECT_NEAR(a.soft_iou, 3.0 / 4.0, 1e-6);
  EXPECT_THROW(foreground_agreement(fg, cv::Mat(4, 4, CV_32F)), Error);
}

}  // namespace
}  // namespace hypotrack
