// MoveNet through Node on a committed real frame (data/frames/pose2sim_cam01_f000_athlete.png,
// 192×360, the athlete about 326 px tall) against keypoints placed by hand on it, and the crop
// logic following one of two people. Needs Node and the npm packages (scripts/setup.sh).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "hypotrack/keypoints/detector.hpp"

namespace hypotrack {
namespace {

struct HandChecked {
  const char* name;
  float x, y;
};

// Read off the frame by eye at 5x zoom (docs/keypoints.md): the athlete faces the camera, so his
// left side is the image's right.
constexpr HandChecked kHandChecked[] = {
    {"nose", 128, 66},         {"left_shoulder", 142, 92}, {"right_shoulder", 82, 90},
    {"left_hip", 125, 185},    {"right_hip", 88, 185},     {"left_knee", 117, 264},
    {"right_knee", 82, 262},   {"left_ankle", 100, 325},   {"right_ankle", 72, 296}};
constexpr float kTolerance = 0.06f * 326.0f;   // 6% of his height

cv::Mat athlete() {
  const cv::Mat image = cv::imread((std::filesystem::path(HYPOTRACK_DATA_DIR) / "frames/pose2sim_cam01_f000_athlete.png").string());
  EXPECT_FALSE(image.empty());
  return image;
}

void expect_near_hand_checked(const KeypointSet& found, float dx = 0, float dy = 0) {
  for (const HandChecked& h : kHandChecked) {
    const Keypoint2D& k = found[static_cast<std::size_t>(coco_keypoint_index(h.name))];
    EXPECT_LT(std::hypot(k.x - (h.x + dx), k.y - (h.y + dy)), kTolerance)
        << h.name << " at (" << k.x << ", " << k.y << "), by hand (" << h.x + dx << ", " << h.y + dy << ")";
    EXPECT_GT(k.confidence, 0.3f) << h.name;
  }
}

TEST(Detector, ThunderFindsTheHandCheckedKeypoints) {
  KeypointDetector detector({MovenetModel::Thunder});
  const cv::Mat image = athlete();
  expect_near_hand_checked(detector.detect(image));
  // He fills the frame: the crop about his keypoints is the whole frame again, no second pass.
  EXPECT_EQ(detector.inferences(), 1);
  // A crop given off-centre still maps back to the same pixels.
  expect_near_hand_checked(detector.detect(image, CropSquare{-40, 10, 330}));
  // Small in a larger frame: the whole frame, then the crop about the keypoints it found.
  cv::Mat large(720, 720, CV_8UC3, cv::Scalar::all(0));
  image.copyTo(large(cv::Rect(300, 200, image.cols, image.rows)));
  expect_near_hand_checked(detector.detect(large), 300, 200);
  EXPECT_EQ(detector.inferences(), 4);
}

TEST(Detector, LightningFindsTheHandCheckedKeypoints) {
  KeypointDetector detector({MovenetModel::Lightning});
  expect_near_hand_checked(detector.detect(athlete()));
}

// Several images at once are spread over the Node processes and answered as one at a time are:
// the same model on the same input gives the same keypoints in any process.
TEST(Detector, ImagesDetectedTogetherAreDetectedAsAlone) {
  const cv::Mat one = athlete();
  cv::Mat flipped;
  cv::flip(one, flipped, 1);
  const std::vector<cv::Mat> images = {one, flipped, one};
  const std::vector<std::optional<CropSquare>> crops = {std::nullopt, std::nullopt, CropSquare{-40, 10, 330}};
  DetectorOptions options{MovenetModel::Lightning};
  options.processes = 2;
  KeypointDetector together(options);
  EXPECT_EQ(together.processes(), 2);
  const std::vector<KeypointSet> found = together.detect(images, crops);
  options.processes = 1;
  KeypointDetector alone(options);
  ASSERT_EQ(found.size(), images.size());
  for (std::size_t i = 0; i < images.size(); ++i) {
    const KeypointSet single = alone.detect(images[i], crops[i]);
    for (int k = 0; k < kCocoKeypointCount; ++k) {
      EXPECT_EQ(found[i][static_cast<std::size_t>(k)].x, single[static_cast<std::size_t>(k)].x) << i << " " << k;
      EXPECT_EQ(found[i][static_cast<std::size_t>(k)].y, single[static_cast<std::size_t>(k)].y) << i << " " << k;
      EXPECT_EQ(found[i][static_cast<std::size_t>(k)].confidence, single[static_cast<std::size_t>(k)].confidence) << i << " " << k;
    }
  }
  EXPECT_EQ(together.inferences(), alone.inferences());
  // One per core, but never more than the images handed over at once.
  DetectorOptions one_view{MovenetModel::Lightning};
  one_view.views = 1;
  EXPECT_EQ(KeypointDetector(one_view).processes(), 1);
}

// The athlete twice, side by side, a gap as wide as him between.
cv::Mat two_athletes() {
  const cv::Mat one = athlete();
  cv::Mat two(one.rows, 3 * one.cols, CV_8UC3, cv::Scalar::all(0));
  one.copyTo(two(cv::Rect(0, 0, one.cols, one.rows)));
  one.copyTo(two(cv::Rect(2 * one.cols, 0, one.cols, one.rows)));
  return two;
}

TEST(Detector, TheCropFollowsOnePersonOfTwo) {
  // Each followed over frames by where it started.
  const cv::Mat one = athlete(), two = two_athletes();
  KeypointDetector detector({MovenetModel::Thunder});
  const float dx = 2.0f * one.cols;
  KeypointFollower right(detector, {CropSquare{static_cast<int>(dx) - 10, 0, one.rows}});
  for (int frame = 0; frame < 3; ++frame) expect_near_hand_checked(right.next(std::span(&two, 1)).front(), dx);
  // Started from a foreground mask of the left one alone.
  cv::Mat mask(two.size(), CV_8U, cv::Scalar(0));
  mask(cv::Rect(60, 20, 100, 330)).setTo(255);
  KeypointFollower left(detector, {std::nullopt});
  const int before = detector.inferences();
  for (int frame = 0; frame < 3; ++frame) expect_near_hand_checked(left.next(std::span(&two, 1), std::span(&mask, 1)).front());
  EXPECT_EQ(detector.inferences() - before, 4);   // two in the first frame, one in each after
}

// With no hint (init), the search crops find both people, each once.
TEST(Detector, CandidatesAreEveryPersonOnceWithoutAHint) {
  const cv::Mat one = athlete(), two = two_athletes();
  KeypointDetector detector({MovenetModel::Thunder});
  const std::vector<std::vector<KeypointSet>> found = detector.candidates(std::span(&two, 1));
  ASSERT_EQ(found.size(), 1u);
  ASSERT_EQ(found[0].size(), 2u);
  const bool left_first = found[0][0][0].x < found[0][1][0].x;
  expect_near_hand_checked(found[0][left_first ? 0 : 1]);
  expect_near_hand_checked(found[0][left_first ? 1 : 0], 2.0f * one.cols);
}

}  // namespace
}  // namespace hypotrack
