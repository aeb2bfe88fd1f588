// Edge distance images against OpenCV's own distance transform, saturation, and Menezes'
// moving-edge variant.
#include "hypotrack/observe/edges.hpp"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "hypotrack/util/error.hpp"

namespace hypotrack {
namespace {

cv::Mat square_scene(int x) {
  cv::Mat image(80, 120, CV_8UC3, cv::Scalar::all(30));
  cv::rectangle(image, cv::Rect(x, 20, 30, 30), cv::Scalar::all(220), cv::FILLED);
  return image;
}

TEST(Edges, DistanceIsTheSaturatedDistanceTransformOfCanny) {
  const cv::Mat image = square_scene(20);
  EdgeOptions o;
  o.saturation = 20;
  EdgeExtractor extractor(o);
  cv::Mat edges, distance;
  extractor.apply(image, edges, distance);
  cv::Mat grey, canny, reference;
  cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  cv::Canny(grey, canny, o.canny_low, o.canny_high);
  EXPECT_EQ(cv::norm(edges, canny, cv::NORM_INF), 0.0);
  cv::distanceTransform(~canny, reference, cv::DIST_L2, cv::DIST_MASK_3);
  for (int y = 0; y < image.rows; ++y)
    for (int x = 0; x < image.cols; ++x)
      ASSERT_NEAR(distance.at<std::uint8_t>(y, x), std::min(20.0f, reference.at<float>(y, x)), 0.5f) << x << "," << y;
  // On an edge 0; far away the saturation.
  double nearest = 255;
  cv::minMaxLoc(distance(cv::Rect(34, 19, 3, 3)), &nearest);
  EXPECT_EQ(nearest, 0.0);
  EXPECT_EQ(distance.at<std::uint8_t>(75, 115), 20);
}

// The extractor computes Canny from its own Sobel derivatives (faster): on real frames the edges
// must be exactly cv::Canny's on the grey image.
TEST(Edges, CannyFromDerivativesIsOpenCvCannyOnRealFrames) {
  const std::string path = std::string(HYPOTRACK_SHARED_DATA) + "/video/opencv/vtest.avi";
  cv::VideoCapture capture(path);
  if (!capture.isOpened()) GTEST_SKIP() << "no " << path;
  EdgeExtractor extractor;
  cv::Mat frame, edges, distance, grey, canny;
  for (int i = 0; i < 5 && capture.read(frame); ++i) {
    extractor.apply(frame, edges, distance);
    cv::cvtColor(frame, grey, cv::COLOR_BGR2GRAY);
    cv::Canny(grey, canny, EdgeOptions{}.canny_low, EdgeOptions{}.canny_high);
    EXPECT_GT(cv::countNonZero(canny), 1000);
    EXPECT_EQ(cv::countNonZero(edges != canny), 0) << "frame " << i;
  }
}

TEST(Edges, GradientMethodFindsTheSameOutline) {
  EdgeOptions o;
  o.method = EdgeMethod::Gradient;
  EdgeExtractor extractor(o);
  cv::Mat edges, distance;
  extractor.apply(square_scene(20), edges, distance);
  EXPECT_GT(edges.at<std::uint8_t>(35, 20) + edges.at<std::uint8_t>(35, 19), 0);   // left side of the square
  EXPECT_EQ(edges.at<std::uint8_t>(35, 35), 0);                                    // inside
  EXPECT_EQ(cv::countNonZero(edges(cv::Rect(70, 0, 50, 80))), 0);
}

TEST(Edges, MovingEdgesAreCheaperByK) {
  // A static bar and a square that moves: the square's new edges appear in the frame difference.
  const auto scene = [](int x) {
    cv::Mat image = square_scene(x);
    cv::rectangle(image, cv::Rect(110, 5, 8, 70), cv::Scalar::all(200), cv::FILLED);
    return image;
  };
  EdgeOptions o;
  o.moving = true;
  o.moving_k = 0.5;
  o.saturation = 60;
  EdgeExtractor moving(o);
  EdgeOptions s = o;
  s.moving = false;
  EdgeExtractor still(s);
  cv::Mat e, d_moving, d_static;
  moving.apply(scene(20), e, d_moving);
  moving.apply(scene(30), e, d_moving);
  still.apply(scene(30), e, d_static);
  // Between the square and the bar: the nearest edge is the static bar's (about 20 px), the
  // moving square's is about 30 px away, 15 after K, so min(I_DT, K · I'_DT) takes the moving one.
  EXPECT_NEAR(d_static.at<std::uint8_t>(40, 90), 19, 2);
  EXPECT_NEAR(d_moving.at<std::uint8_t>(40, 90), 15, 2);
  EXPECT_LT(d_moving.at<std::uint8_t>(40, 90), d_static.at<std::uint8_t>(40, 90));
  // Next to the static bar both agree (its edges did not move).
  EXPECT_EQ(d_moving.at<std::uint8_t>(40, 107), d_static.at<std::uint8_t>(40, 107));
  // Near the moving square the moving image is K times the static one (no closer static edge).
  EXPECT_NEAR(d_moving.at<std::uint8_t>(35, 70), 0.5 * d_static.at<std::uint8_t>(35, 70), 1.0);
}

TEST(Edges, BadOptionsNameTheField) {
  EdgeOptions o;
  o.saturation = 0;
  try {
    EdgeExtractor{o};
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("saturation"), std::string::npos);
  }
}

}  // namespace
}  // namespace hypotrack
