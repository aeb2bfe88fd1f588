// The per-view observation pipeline: working size and camera scaling, outputs, timings, state,
// and refused input.
#include "hypotrack/observe/observer.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <iostream>
#include <opencv2/imgproc.hpp>

#include "hypotrack/observe/colour_bins.hpp"
#include "hypotrack/util/error.hpp"

namespace hypotrack {
namespace {

Camera test_camera() {
  Camera c = look_at_camera(320, 240, {0.3, 1.2, 4.0}, {0.0, 1.0, 0.0}, 2.0, 0.8);
  c.name = "test";
  c.distortion = {-0.1, 0.01, 0.0, 0.0, 0.0};
  return c;
}

// A new observer restored from the given one's cv::FileStorage state.
ViewObserver round_trip(const ViewObserver& observer, const ObserverOptions& o) {
  cv::FileStorage out(".yml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY);
  observer.write_state(out);
  cv::FileStorage in(out.releaseAndGetString(), cv::FileStorage::READ | cv::FileStorage::MEMORY);
  ViewObserver restored(test_camera(), o);
  restored.read_state(in.root());
  return restored;
}

cv::Mat observe(ViewObserver& observer, const cv::Mat& frame) {
  observer.observe(frame);
  return observer.foreground().clone();
}

TEST(Observer, ScaledCameraProjectsOntoTheResizedImage) {
  const Camera c = test_camera();
  const Camera half = scaled_camera(c, 160, 120);
  for (const glm::dvec3 p : {glm::dvec3(0, 1, 0), glm::dvec3(0.4, 0.2, -0.3), glm::dvec3(-0.6, 1.8, 0.5)}) {
    const glm::dvec2 full = c.project(p), small = half.project(p);
    EXPECT_NEAR(small.x, 0.5 * full.x, 1e-9);
    EXPECT_NEAR(small.y, 0.5 * full.y, 1e-9);
  }
}

TEST(Observer, ObservesAFrameAtTheWorkingSize) {
  ObserverOptions o;
  o.work_size = {160, 120};
  ViewObserver observer(test_camera(), o);
  EXPECT_EQ(observer.camera().width, 160);
  EXPECT_EQ(observer.camera().distortion[0], 0.0);
  cv::Mat frame(240, 320, CV_8UC3, cv::Scalar(90, 120, 60));
  cv::rectangle(frame, cv::Rect(100, 60, 80, 120), cv::Scalar(30, 30, 200), cv::FILLED);
  cv::Mat empty(240, 320, CV_8UC3, cv::Scalar(90, 120, 60));
  const cv::Mat leading[2] = {empty, empty};
  observer.initialise_background(leading, BackgroundInit::Mean);
  observer.observe(frame);
  const ViewObservation v = observer.view();
  ASSERT_EQ(v.width, 160);
  ASSERT_EQ(v.bins.size(), 160u * 120u);
  ASSERT_EQ(v.foreground.size(), 160u * 120u);
  ASSERT_EQ(v.edge_distance.size(), 160u * 120u);
  EXPECT_EQ(v.bins[60 * 160 + 70], colour_bin(30, 30, 200));   // inside the red box, half scale
  EXPECT_GT(v.foreground[60 * 160 + 70], 250);
  EXPECT_LT(v.foreground[5 * 160 + 5], 5);
  EXPECT_EQ(observer.mask().at<std::uint8_t>(60, 70), 255);
  EXPECT_GT(observer.times().total_ms, 0.0);
  EXPECT_GE(observer.times().total_ms, observer.times().background_ms);
  // State round trip through cv::FileStorage.
  ViewObserver restored = round_trip(observer, o);
  EXPECT_EQ(cv::norm(observe(restored, frame), observe(observer, frame), cv::NORM_INF), 0.0);   // both from the saved state
}

// foreground_at_input: the model runs at 320×240 and p_f is its area share at 160×120, so a box
// edge on an odd input column gives its working pixel p_f ≈ ½ (the downscaled frame's colour mix
// gives 0 or 1). The model's state is the input size's, and a working-size state is refused.
TEST(Observer, ForegroundAtTheInputSizeIsTheAreaShare) {
  ObserverOptions o;
  o.work_size = {160, 120};
  o.foreground_at_input = true;
  o.undistort = false;   // box edges stay on their columns
  ViewObserver observer(test_camera(), o);
  cv::Mat empty(240, 320, CV_8UC3, cv::Scalar(90, 120, 60)), frame = empty.clone();
  cv::rectangle(frame, cv::Rect(101, 60, 80, 120), cv::Scalar(30, 30, 200), cv::FILLED);   // columns 101..180
  const cv::Mat leading[2] = {empty, empty};
  observer.initialise_background(leading, BackgroundInit::Mean);
  observer.observe(frame);
  const cv::Mat& p = observer.foreground();
  ASSERT_EQ(p.size(), cv::Size(160, 120));
  EXPECT_EQ(p.at<std::uint8_t>(60, 49), 0);
  EXPECT_NEAR(p.at<std::uint8_t>(60, 50), 128, 1);   // working column 50 = input 100, 101: one of two inside
  EXPECT_EQ(p.at<std::uint8_t>(60, 51), 255);
  EXPECT_NEAR(cv::sum(p)[0] / 255.0, 40.0 * 60.0, 1.0);   // the box's area at half scale, exactly
  ViewObserver restored = round_trip(observer, o);
  EXPECT_EQ(cv::norm(observe(restored, frame), p, cv::NORM_INF), 0.0);
  ObserverOptions work = o;
  work.foreground_at_input = false;
  ViewObserver other(test_camera(), work);
  other.initialise_background(leading, BackgroundInit::Mean);
  EXPECT_THROW(restored.read_state_bytes(other.state_bytes()), Error);
}

TEST(Observer, RefusesWrongSizesAndBadOptions) {
  ObserverOptions o;
  o.work_size = {160, 120};
  ViewObserver observer(test_camera(), o);
  try {
    observer.observe(cv::Mat(100, 100, CV_8UC3, cv::Scalar::all(0)));
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("camera 'test' is 320x240 but the frame is 100x100"), std::string::npos);
  }
  EXPECT_THROW(observer.view(), Error);
  o.work_size = {640, 480};
  EXPECT_THROW(ViewObserver(test_camera(), o), Error);   // larger than the camera
  EXPECT_EQ(parse_work_size("640x480"), cv::Size(640, 480));
  EXPECT_THROW(parse_work_size("640"), Error);
  EXPECT_THROW(parse_work_size("0x480"), Error);
  EXPECT_THAT([] { parse_work_size("abc", "--coarse-work-size"); },
              ::testing::ThrowsMessage<Error>(::testing::HasSubstr("--coarse-work-size 'abc': expected WxH")));
}

// Issue target: observation state for 4 views at 640 × 480 under 200 MiB (with the appearance
// model: tests/likelihood; its histograms are a few MiB).
TEST(Observer, FourViewsAt640x480FitInTheMemoryBudget) {
  Camera c = look_at_camera(640, 480, {0.3, 1.2, 4.0}, {0.0, 1.0, 0.0}, 2.0, 0.8);
  c.distortion = {-0.1, 0.01, 0.0, 0.0, 0.0};
  ObserverOptions o;
  o.edge.moving = true;
  std::size_t total = 0;
  cv::Mat frame(480, 640, CV_8UC3);
  cv::randu(frame, cv::Scalar::all(0), cv::Scalar::all(255));
  for (int v = 0; v < 4; ++v) {
    ViewObserver observer(c, o);
    observer.observe(frame);
    observer.observe(frame);   // the moving-edge scratch exists from the second frame
    total += observer.memory_bytes();
  }
  RecordProperty("bytes_4_views", std::to_string(total));
  std::cout << "observation state, 4 views at 640x480: " << total / (1024.0 * 1024.0) << " MiB\n";
  EXPECT_LT(total, 200u << 20);
}

}  // namespace
}  // namespace hypotrack
