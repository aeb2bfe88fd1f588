#include "hypotrack/io/calibration.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/persistence.hpp>
#include <sstream>
#include <unistd.h>

#include "hypotrack/util/error.hpp"

namespace hypotrack {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

class CalibrationTest : public ::testing::Test {
protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("hypotrack_calibration_test_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  fs::path write(const std::string& name, const std::string& text) {
    const fs::path p = dir_ / name;
    std::ofstream(p, std::ios::binary) << text;
    return p;
  }
  // The message `read` gives for `text` written to `name`, which must be rejected and named.
  template <typename Read>
  std::string rejection(const std::string& name, const std::string& text, Read read) {
    const fs::path p = write(name, text);
    try {
      read(p);
    } catch (const Error& e) {
      const std::string what = e.what();
      EXPECT_THAT(what, HasSubstr(p.string()));
      return what;
    }
    ADD_FAILURE() << "accepted:\n" << text;
    return {};
  }
  std::string yaml_error(const std::string& text) {
    return rejection("bad.yaml", text, [](const fs::path& p) { read_calibration(p); });
  }
  std::string qca_error(const std::string& text) {
    return rejection("bad.qca.txt", text, [](const fs::path& p) { import_qualisys(p); });
  }

  fs::path dir_;
};

std::vector<Camera> sample_cameras() {
  Camera a = look_at_camera(640, 480, {2.0, 1.6, 4.0}, {0.0, 1.0, 0.0}, 2.0, 0.8);
  a.name = "left";
  a.cx = 321.123456789;
  a.distortion = {-0.05, 0.13, 0.0006, -0.0007, 0.001};
  Camera b;
  b.name = "top";
  b.width = 200;
  b.height = 100;
  b.orthographic = true;
  b.fx = b.fy = 50.0;
  b.cx = 100.0;
  b.cy = 50.0;
  b.R = glm::dmat3(1, 0, 0, 0, 0, -1, 0, 1, 0);  // looking down −Y
  b.t = {0.0, 0.0, 5.0};
  return {a, b};
}

// A camera entry for hand-written YAML tests.
std::string yaml_camera(const std::string& matrix = "[ 500., 0., 320., 0., 500., 240., 0., 0., 1. ]",
                        const std::string& rotation = "rows: 3\n      cols: 3\n      dt: d\n      data: [ 1., 0., 0., 0., 1., 0., 0., 0., 1. ]") {
  return "  - name: c1\n"
         "    image_width: 640\n"
         "    image_height: 480\n"
         "    camera_matrix: !!opencv-matrix\n      rows: 3\n      cols: 3\n      dt: d\n      data: " + matrix + "\n"
         "    distortion_coefficients: !!opencv-matrix\n      rows: 5\n      cols: 1\n      dt: d\n      data: [ 0., 0., 0., 0., 0. ]\n"
         "    rotation: !!opencv-matrix\n      " + rotation + "\n"
         "    translation: !!opencv-matrix\n      rows: 3\n      cols: 1\n      dt: d\n      data: [ 0., 0., 3. ]\n";
}

TEST_F(CalibrationTest, RoundTripIsExact) {
  const auto cameras = sample_cameras();
  const fs::path p = dir_ / "cams.yaml";
  write_calibration(p, cameras);
  std::ifstream in(p);
  std::string first;
  std::getline(in, first);
  EXPECT_EQ(first, "%YAML:1.0");
  const auto back = read_calibration(p);
  ASSERT_EQ(back.size(), cameras.size());
  for (std::size_t i = 0; i < cameras.size(); ++i) {
    const Camera &a = cameras[i], &b = back[i];
    EXPECT_EQ(a.name, b.name);
    EXPECT_EQ(a.width, b.width);
    EXPECT_EQ(a.height, b.height);
    EXPECT_EQ(a.orthographic, b.orthographic);
    EXPECT_DOUBLE_EQ(a.fx, b.fx);
    EXPECT_DOUBLE_EQ(a.fy, b.fy);
    EXPECT_DOUBLE_EQ(a.cx, b.cx);
    EXPECT_DOUBLE_EQ(a.cy, b.cy);
    EXPECT_EQ(a.distortion, b.distortion);
    for (int c = 0; c < 3; ++c) {
      for (int r = 0; r < 3; ++r) EXPECT_EQ(a.R[c][r], b.R[c][r]);
      EXPECT_EQ(a.t[c], b.t[c]);
    }
  }
  // No temporary file is left beside the output.
  EXPECT_EQ(std::distance(fs::directory_iterator(dir_), fs::directory_iterator()), 1);
}

TEST_F(CalibrationTest, FileKeepsOpenCvPixelConvention) {
  const auto cameras = sample_cameras();
  const fs::path p = dir_ / "cams.yaml";
  write_calibration(p, cameras);
  cv::FileStorage in(p.string(), cv::FileStorage::READ);
  cv::Mat k;
  in["cameras"][0]["camera_matrix"] >> k;
  EXPECT_DOUBLE_EQ(k.at<double>(0, 2), cameras[0].cx - 0.5);
  EXPECT_DOUBLE_EQ(k.at<double>(1, 2), cameras[0].cy - 0.5);
  // The same physical point lands on the same spot of the image for OpenCV and for hypotrack.
  const glm::dvec3 x{0.3, 1.2, -0.1};
  cv::Vec3d rvec;
  cv::Rodrigues(opencv_rotation(cameras[0]), rvec);
  std::vector<cv::Point2d> image;
  cv::projectPoints(std::vector<cv::Point3d>{{x.x, x.y, x.z}}, rvec, opencv_translation(cameras[0]), opencv_camera_matrix(cameras[0]),
                    opencv_distortion(cameras[0]), image);
  const glm::dvec2 ours = cameras[0].project_distorted(x);
  EXPECT_NEAR(image[0].x + 0.5, ours.x, 1e-9);
  EXPECT_NEAR(image[0].y + 0.5, ours.y, 1e-9);
}

TEST_F(CalibrationTest, AcceptsRodriguesRotationAndFourDistortionTerms) {
  std::string text = "%YAML:1.0\n---\ncameras:\n" +
                     yaml_camera("[ 500., 0., 320., 0., 500., 240., 0., 0., 1. ]",
                                 "rows: 3\n      cols: 1\n      dt: d\n      data: [ 0., 3.14159265358979, 0. ]");
  const auto cams = read_calibration(write("rodrigues.yaml", text));
  ASSERT_EQ(cams.size(), 1u);
  EXPECT_NEAR(cams[0].R[0][0], -1.0, 1e-12);
  EXPECT_NEAR(cams[0].R[1][1], 1.0, 1e-12);
  EXPECT_DOUBLE_EQ(cams[0].cx, 320.5);
}

TEST_F(CalibrationTest, RejectsBadFiles) {
  const std::string header = "%YAML:1.0\n---\n";
  EXPECT_THAT(yaml_error("cameras: []\n"), HasSubstr("%YAML:1.0"));
  EXPECT_THAT(yaml_error(header + "cams: 1\n"), HasSubstr("missing key 'cameras'"));
  EXPECT_THAT(yaml_error(header + "cameras: 3\n"), HasSubstr("'cameras' must be a sequence"));
  EXPECT_THAT(yaml_error(header + "cameras: [ {: : }\n"), HasSubstr("malformed"));
  std::string missing = yaml_camera();
  missing.erase(missing.find("    camera_matrix"), missing.find("    distortion") - missing.find("    camera_matrix"));
  EXPECT_THAT(yaml_error(header + "cameras:\n" + missing), HasSubstr("camera 'c1': missing key 'camera_matrix'"));
  EXPECT_THAT(yaml_error(header + "cameras:\n" + yaml_camera("[ 500., 0., 320., 0., 500., 240., 0., 0., 1. ]",
                                                            "rows: 2\n      cols: 2\n      dt: d\n      data: [ 1., 0., 0., 1. ]")),
              HasSubstr("camera 'c1': 'rotation' is 2x2, expected 3x3 or 3x1 or 1x3"));
  EXPECT_THAT(yaml_error(header + "cameras:\n" + yaml_camera("[ 500., 0., 320., 0., 500., 240., 0., 0., 1. ]",
                                                            "rows: 3\n      cols: 3\n      dt: d\n      data: [ 1., 0., 0., 0., 1., 0., 0., 0., 2. ]")),
              HasSubstr("camera 'c1': rotation is not orthonormal"));
  EXPECT_THAT(yaml_error(header + "cameras:\n" + yaml_camera("[ 500., 0., 320., 0., 500., 240., 0., 1., 1. ]")),
              HasSubstr("camera 'c1': camera_matrix is not of the form"));
  EXPECT_THAT(yaml_error(header + "cameras:\n" + yaml_camera("[ -5., 0., 320., 0., 500., 240., 0., 0., 1. ]")),
              HasSubstr("camera 'c1': focal lengths"));
  EXPECT_THAT(yaml_error(header + "cameras:\n" + yaml_camera() + yaml_camera()), HasSubstr("'c1' appears twice"));
  std::string no_name = yaml_camera();
  no_name.replace(no_name.find("name: c1"), 8, "label: c1");
  EXPECT_THAT(yaml_error(header + "cameras:\n" + no_name), HasSubstr("camera #1: missing key 'name'"));
  EXPECT_THROW(read_calibration(dir_ / "absent.yaml"), Error);
}

TEST(FitToVideo, KeepsKAndRejectsLargerVideos) {
  Camera c = sample_cameras()[0];
  ASSERT_EQ(c.width, 640);
  const Camera before = c;
  fit_to_video(c, 640 - kMaxCropPixels, 480, "v.mp4");
  EXPECT_EQ(c.width, 640 - kMaxCropPixels);
  EXPECT_EQ(c.fx, before.fx);
  EXPECT_EQ(c.cx, before.cx);
  EXPECT_THROW(fit_to_video(c, 640 - kMaxCropPixels + 1, 480, "v.mp4"), Error);
  try {
    fit_to_video(c, 640 - kMaxCropPixels, 481, "v.mp4");
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("v.mp4: camera 'left': the video (624x481) is larger"));
  }
}

// A video smaller than a crop (a scaled copy, 120x90 of a 160x120 camera) has another K: an
// error naming the video, both sizes and the camera, not a track that never sees the person.
TEST(FitToVideo, RejectsVideosOfAnotherSize) {
  Camera c = sample_cameras()[0];
  try {
    fit_to_video(c, 480, 360, "small.mp4");
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), "small.mp4: camera 'left': the video is 480x360 but the camera is calibrated for "
                                     "640x480 (a video may lack at most 16 pixels a side of the calibrated field of "
                                     "view); give a calibration of the video's size");
  }
  EXPECT_THROW(fit_to_video(c, 640, 480 - kMaxCropPixels - 1, "v.mp4"), Error);
  EXPECT_EQ(c.width, 640);
}

TEST_F(CalibrationTest, InvalidCameraLeavesNoFile) {
  auto cameras = sample_cameras();
  cameras[1].fx = 0.0;
  const fs::path p = dir_ / "out.yaml";
  EXPECT_THROW(write_calibration(p, cameras), Error);
  EXPECT_TRUE(fs::is_empty(dir_));
}

// ---- the Qualisys calibration of Pose2Sim's demo -------------------------------------------

std::vector<Camera> pose2sim_cameras() { return import_qualisys(fs::path(HYPOTRACK_DATA_DIR) / "calib/pose2sim_Calib.qca.txt"); }

TEST(Qualisys, ImportsFourPortraitCameras) {
  const auto cams = pose2sim_cameras();
  ASSERT_EQ(cams.size(), 4u);
  for (int i = 0; i < 4; ++i) {
    const Camera& c = cams[i];
    EXPECT_EQ(c.name, "cam0" + std::to_string(i + 1));
    EXPECT_EQ(c.width, 1088);  // fov_video 0..1087 × 0..1919: portrait
    EXPECT_EQ(c.height, 1920);
    EXPECT_NEAR(c.fx, 1680.0, 10.0);
    EXPECT_NEAR(c.fx, c.fy, 1.0);
    EXPECT_NEAR(c.cx, 0.5 * c.width, 0.05 * c.width);  // the principal point near the middle of a portrait frame
    EXPECT_NEAR(c.cy, 0.5 * c.height, 0.05 * c.height);
    EXPECT_NEAR(glm::determinant(c.R), 1.0, 1e-9);
    const glm::dmat3 gram = glm::transpose(c.R) * c.R;
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) EXPECT_NEAR(gram[a][b], a == b ? 1.0 : 0.0, 1e-9);
  }
  EXPECT_DOUBLE_EQ(cams[0].fx, 107599.671875 / 64);
  EXPECT_DOUBLE_EQ(cams[0].cx, 34110.316406 / 64 + 0.5);
  EXPECT_DOUBLE_EQ(cams[0].distortion[0], -0.046183);
  EXPECT_DOUBLE_EQ(cams[0].distortion[3], 0.00069);
}

TEST(Qualisys, CamerasSeeTheCaptureVolumeConsistently) {
  const auto cams = pose2sim_cameras();
  const glm::dvec3 subject{0.0, 1.0, 0.0};  // 1 m above the floor origin, Y up
  for (const Camera& c : cams) {
    SCOPED_TRACE(c.name);
    const glm::dvec3 centre = c.centre();
    EXPECT_GT(centre.y, 1.5);  // mounted 1.7–2.1 m above the floor
    EXPECT_LT(centre.y, 2.5);
    const double distance = glm::length(centre - subject);
    EXPECT_GT(distance, 2.0);
    EXPECT_LT(distance, 5.0);
    EXPECT_GT(c.to_camera(subject).z, 2.0);  // in front
    const glm::dvec2 p = c.project_distorted(subject);
    EXPECT_GT(p.x, 0.0);
    EXPECT_LT(p.x, c.width);
    EXPECT_GT(p.y, 0.0);
    EXPECT_LT(p.y, c.height);
    // Upright: the head of a standing person is well above the feet in every (portrait) image.
    const glm::dvec2 head = c.project(subject + glm::dvec3(0, 0.8, 0));
    const glm::dvec2 feet = c.project(subject - glm::dvec3(0, 1.0, 0));
    EXPECT_LT(head.y, feet.y - 500.0);
    EXPECT_LT(std::abs(head.x - feet.x), 0.5 * (feet.y - head.y));  // tilted < 27° by perspective
  }
}

TEST(Qualisys, EveryPairTriangulatesTheSamePoints) {
  const auto cams = pose2sim_cameras();
  const std::vector<glm::dvec3> points{{0.0, 1.0, 0.0}, {0.5, 0.2, -0.3}, {-0.4, 1.7, 0.4}, {0.3, 1.3, 0.6}};
  // Through OpenCV only: distorted pixels → cv::undistortPoints → cv::triangulatePoints.
  auto observe = [&](const Camera& c) {
    std::vector<cv::Point2d> distorted, ideal;
    for (const auto& x : points) {
      const glm::dvec2 p = c.project_distorted(x) - glm::dvec2(0.5);  // to OpenCV's pixel convention
      distorted.emplace_back(p.x, p.y);
    }
    cv::undistortPoints(distorted, ideal, opencv_camera_matrix(c), opencv_distortion(c), cv::noArray(),
                        opencv_camera_matrix(c), cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 50, 1e-12));
    return ideal;
  };
  auto projection = [](const Camera& c) {
    cv::Matx34d rt;
    const cv::Matx33d r = opencv_rotation(c);
    const cv::Vec3d t = opencv_translation(c);
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) rt(i, j) = r(i, j);
      rt(i, 3) = t(i);
    }
    return cv::Mat(opencv_camera_matrix(c) * rt);
  };
  for (std::size_t a = 0; a < cams.size(); ++a)
    for (std::size_t b = a + 1; b < cams.size(); ++b) {
      SCOPED_TRACE(cams[a].name + " + " + cams[b].name);
      cv::Mat homogeneous;
      cv::triangulatePoints(projection(cams[a]), projection(cams[b]), observe(cams[a]), observe(cams[b]), homogeneous);
      for (std::size_t i = 0; i < points.size(); ++i) {
        const double w = homogeneous.at<double>(3, static_cast<int>(i));
        const glm::dvec3 x{homogeneous.at<double>(0, static_cast<int>(i)) / w,
                           homogeneous.at<double>(1, static_cast<int>(i)) / w,
                           homogeneous.at<double>(2, static_cast<int>(i)) / w};
        EXPECT_LT(glm::length(x - points[i]), 1e-4) << i;
      }
    }
}

TEST(Qualisys, SharedCopyMatchesCommittedSample) {
  const fs::path shared = fs::path(HYPOTRACK_SHARED_DATA) / "video/pose2sim_single/Calib.qca.txt";
  if (!fs::exists(shared)) GTEST_SKIP() << "no shared data at " << shared;
  const auto a = import_qualisys(shared);
  const auto b = pose2sim_cameras();
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) EXPECT_EQ(a[i].t, b[i].t);
}

TEST_F(CalibrationTest, QualisysErrorsNameFileAndLine) {
  const std::string head = "<?xml version='1.0'?>\n<calibration>\n <cameras>\n";
  const std::string camera =
      "  <camera active=\"1\" serial=\"c7\">\n"
      "   <fov_video bottom=\"479\" left=\"0\" right=\"639\" top=\"0\"/>\n"
      "   <transform r11=\"1\" r12=\"0\" r13=\"0\" r21=\"0\" r22=\"1\" r23=\"0\" r31=\"0\" r32=\"0\" r33=\"1\" x=\"0\" y=\"0\" z=\"0\"/>\n"
      "   <intrinsic centerPointU=\"20480\" centerPointV=\"15360\" focalLengthU=\"32000\" focalLengthV=\"32000\" "
      "radialDistortion1=\"0\" radialDistortion2=\"0\" radialDistortion3=\"0\" skew=\"0\" tangentalDistortion1=\"0\" tangentalDistortion2=\"0\"/>\n"
      "  </camera>\n";
  const std::string tail = " </cameras>\n</calibration>\n";
  // The hand-written camera itself is fine: 640×480, f = 500 px.
  const auto ok = import_qualisys(write("ok.qca.txt", head + camera + tail));
  ASSERT_EQ(ok.size(), 1u);
  EXPECT_EQ(ok[0].width, 640);
  EXPECT_DOUBLE_EQ(ok[0].fx, 500.0);

  // A 540p video of that field of view: everything scales by a half, in continuous coordinates.
  std::string half = camera;
  half.replace(half.find("serial=\"c7\""), 11, "serial=\"c7\" video_resolution=\"540p\"");
  const auto scaled = import_qualisys(write("half.qca.txt", head + half + tail));
  EXPECT_EQ(scaled[0].width, 320);
  EXPECT_EQ(scaled[0].height, 240);
  EXPECT_DOUBLE_EQ(scaled[0].fx, 250.0);
  EXPECT_DOUBLE_EQ(scaled[0].cx, 0.5 * ok[0].cx);
  half.replace(half.find("540p"), 4, "half");
  EXPECT_THAT(qca_error(head + half + tail), HasSubstr(":4: camera 'c7': video_resolution \"half\""));

  EXPECT_THAT(qca_error(head + camera), HasSubstr(":3: <cameras> is never closed"));
  std::string bad_number = camera;
  bad_number.replace(bad_number.find("r22=\"1\""), 7, "r22=\"1x\"");
  EXPECT_THAT(qca_error(head + bad_number + tail), HasSubstr(":6: camera 'c7': attribute 'r22' of <transform> is not a finite number"));
  std::string missing = camera;
  missing.erase(missing.find(" focalLengthV=\"32000\""), 21);
  EXPECT_THAT(qca_error(head + missing + tail), HasSubstr(":7: camera 'c7': <intrinsic> has no attribute 'focalLengthV'"));
  std::string no_fov = camera;
  no_fov.erase(no_fov.find("   <fov_video"), no_fov.find("   <transform") - no_fov.find("   <fov_video"));
  EXPECT_THAT(qca_error(head + no_fov + tail), HasSubstr(":4: camera 'c7': missing <fov_video>"));
  std::string reflected = camera;
  reflected.replace(reflected.find("r33=\"1\""), 7, "r33=\"-1\"");
  EXPECT_THAT(qca_error(head + reflected + tail), HasSubstr(":4: camera 'c7': rotation is a reflection"));
  EXPECT_THAT(qca_error(head + camera + "</camera>" + tail), HasSubstr(":9: </camera> closes <cameras> from line 3"));
  EXPECT_THAT(qca_error("<other/>\n"), HasSubstr("the root element is <other>"));
  EXPECT_THAT(qca_error("%YAML:1.0\ncameras: []\n"), HasSubstr("not a Qualisys calibration: no XML element found"));
  EXPECT_THAT(qca_error(head + tail), HasSubstr("no active <camera>"));
  EXPECT_THAT(qca_error(head + camera + camera + tail), HasSubstr("'c7' appears twice"));
}

}  // namespace
}  // namespace hypotrack
