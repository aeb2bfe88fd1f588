#include "hypotrack/io/frames.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <sys/stat.h>

#include <fmt/format.h>
#include <fstream>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <unistd.h>

#include "hypotrack/io/calibration.hpp"
#include "hypotrack/util/error.hpp"

namespace hypotrack {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

Camera distorted_camera() {
  Camera c = look_at_camera(320, 240, {0.5, 1.2, 3.0}, {0.0, 1.0, 0.0}, 2.0, 0.8);
  c.name = "lens";
  c.distortion = {-0.25, 0.08, 0.001, -0.0015, 0.0};
  return c;
}

// Brightness-weighted centroid of a small window around `around`.
cv::Point2d centroid(const cv::Mat& gray, cv::Point2d around, int radius) {
  double sw = 0, sx = 0, sy = 0;
  for (int y = static_cast<int>(around.y) - radius; y <= static_cast<int>(around.y) + radius; ++y)
    for (int x = static_cast<int>(around.x) - radius; x <= static_cast<int>(around.x) + radius; ++x) {
      const double w = gray.at<float>(y, x);
      sw += w;
      sx += w * x;
      sy += w * y;
    }
  return {sx / sw, sy / sw};
}

TEST(Undistort, DistortedDotLandsAtTheIdealProjection) {
  const Camera c = distorted_camera();
  // Points seen near the corners, where the lens moves them most.
  for (const glm::dvec2 corner : {glm::dvec2(40, 35), glm::dvec2(285, 30), glm::dvec2(30, 205), glm::dvec2(290, 210)}) {
    SCOPED_TRACE(corner.x);
    const glm::dvec3 x = c.ray(corner.x, corner.y).origin + 3.0 * c.ray(corner.x, corner.y).direction;
    const glm::dvec2 d = c.project_distorted(x), ideal = c.project(x);
    ASSERT_GT(glm::length(d - ideal), 3.0);  // the lens matters here
    // Render a Gaussian dot at the distorted position (pixel centres at +0.5).
    cv::Mat frame(c.height, c.width, CV_32F);
    for (int v = 0; v < c.height; ++v)
      for (int u = 0; u < c.width; ++u) {
        const double dx = u + 0.5 - d.x, dy = v + 0.5 - d.y;
        frame.at<float>(v, u) = static_cast<float>(std::exp(-(dx * dx + dy * dy) / (2 * 1.5 * 1.5)));
      }
    const cv::Mat undistorted = undistort_frame(c, frame);
    const cv::Point2d found = centroid(undistorted, {ideal.x - 0.5, ideal.y - 0.5}, 6);
    EXPECT_NEAR(found.x + 0.5, ideal.x, 0.15);
    EXPECT_NEAR(found.y + 0.5, ideal.y, 0.15);
  }
}

TEST(Undistort, AgreesWithUndistortPoints) {
  const Camera c = distorted_camera();
  std::vector<cv::Point2d> distorted, ideal;
  std::vector<glm::dvec2> expected;
  for (double u = 20; u < c.width; u += 70)
    for (double v = 20; v < c.height; v += 50) {
      const glm::dvec3 x = c.ray(u, v).origin + 3.0 * c.ray(u, v).direction;
      const glm::dvec2 d = c.project_distorted(x);
      distorted.emplace_back(d.x - 0.5, d.y - 0.5);
      expected.push_back(c.project(x));
    }
  cv::undistortPoints(distorted, ideal, opencv_camera_matrix(c), opencv_distortion(c), cv::noArray(), opencv_camera_matrix(c),
                      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 50, 1e-12));
  for (std::size_t i = 0; i < ideal.size(); ++i) {
    EXPECT_NEAR(ideal[i].x + 0.5, expected[i].x, 1e-6);
    EXPECT_NEAR(ideal[i].y + 0.5, expected[i].y, 1e-6);
  }
}

TEST(Undistort, NoDistortionCopiesAndWrongSizeFails) {
  Camera c = distorted_camera();
  c.distortion = {};
  cv::Mat frame(c.height, c.width, CV_8UC3, cv::Scalar(1, 2, 3));
  const cv::Mat out = Undistorter(c).apply(frame);
  EXPECT_EQ(cv::norm(out, frame, cv::NORM_INF), 0.0);
  EXPECT_NE(out.data, frame.data);
  try {
    undistort_frame(c, cv::Mat(10, 10, CV_8UC3));
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("camera 'lens' is 320x240 but the frame is 10x10"));
  }
}

class VideoTest : public ::testing::Test {
protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("hypotrack_frames_test_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string error_of(const fs::path& p, int index) {
    try {
      read_video_frame(p, index);
    } catch (const Error& e) {
      EXPECT_THAT(e.what(), HasSubstr(p.string()));
      return e.what();
    }
    ADD_FAILURE() << "read " << p << " frame " << index;
    return {};
  }
  fs::path dir_;
};

TEST_F(VideoTest, ReadsTheRequestedFrame) {
  // Frame k is uniformly grey at 40·k + 20, easy to tell apart after lossy coding.
  const fs::path video = dir_ / "ramp.avi";
  {
    cv::VideoWriter out(video.string(), cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 10.0, {64, 48});
    ASSERT_TRUE(out.isOpened());
    for (int k = 0; k < 5; ++k) out.write(cv::Mat(48, 64, CV_8UC3, cv::Scalar::all(40 * k + 20)));
  }
  const VideoInfo info = probe_video(video);
  EXPECT_EQ(info.width, 64);
  EXPECT_EQ(info.height, 48);
  EXPECT_EQ(info.frame_count, 5);
  for (int k : {0, 3, 4}) {
    const cv::Mat f = read_video_frame(video, k);
    ASSERT_EQ(f.type(), CV_8UC3);
    EXPECT_NEAR(cv::mean(f)[0], 40 * k + 20, 3.0) << k;
  }
  EXPECT_THAT(error_of(video, 5), HasSubstr("frame 5 out of range: the file has 5 frames"));
  EXPECT_THAT(error_of(video, -1), HasSubstr("out of range"));
  VideoReader reader(video);
  cv::Mat f;
  int n = 0;
  while (reader.read(f)) ++n;
  EXPECT_EQ(n, 5);
}

TEST_F(VideoTest, ReadsAnImageAsOneFrame) {
  const fs::path image = dir_ / "still.png";
  cv::imwrite(image.string(), cv::Mat(8, 16, CV_8UC3, cv::Scalar(10, 20, 30)));
  const cv::Mat f = read_video_frame(image, 0);
  EXPECT_EQ(f.size(), cv::Size(16, 8));
  EXPECT_EQ(f.at<cv::Vec3b>(3, 3), cv::Vec3b(10, 20, 30));
  EXPECT_THAT(error_of(image, 1), HasSubstr("frame 1 out of range: the file has 1 frame"));
}

TEST_F(VideoTest, ClearErrors) {
  EXPECT_THAT(error_of(dir_ / "missing.mp4", 0), HasSubstr("no such file"));
  const fs::path text = dir_ / "notes.mp4";
  std::ofstream(text) << "this is not a video\n";
  EXPECT_THAT(error_of(text, 0), HasSubstr("cannot open as a video or image"));
}

TEST(FrameRange, ParsesLikeAPythonSlice) {
  const FrameRange all = parse_frame_range(":");
  EXPECT_EQ(all.start, 0);
  EXPECT_EQ(all.stop, -1);
  EXPECT_EQ(all.step, 1);
  const FrameRange r = parse_frame_range("10:50:5");
  EXPECT_EQ(r.start, 10);
  EXPECT_EQ(r.stop, 50);
  EXPECT_EQ(r.step, 5);
  EXPECT_TRUE(r.contains(10));
  EXPECT_TRUE(r.contains(45));
  EXPECT_FALSE(r.contains(50));
  EXPECT_FALSE(r.contains(12));
  EXPECT_EQ(parse_frame_range("::2").step, 2);
  EXPECT_EQ(parse_frame_range("7:").start, 7);
  EXPECT_EQ(parse_frame_range(":20").stop, 20);
  for (const char* bad : {"5", "a:b", "1:2:3:4", "-1:5", "9:3", "0:10:0", "1.5:3"}) {
    try {
      parse_frame_range(bad);
      ADD_FAILURE() << bad;
    } catch (const Error& e) {
      EXPECT_THAT(e.what(), HasSubstr(std::string("--frames '") + bad + "'"));
    }
  }
}

TEST(FrameRange, IndicesOfARangeInASequence) {
  EXPECT_EQ(frame_indices(parse_frame_range("10:20:3"), 100, "x"), (std::vector<int>{10, 13, 16, 19}));
  EXPECT_EQ(frame_indices(parse_frame_range("5:8"), 100, "x"), (std::vector<int>{5, 6, 7}));
  EXPECT_EQ(frame_indices(parse_frame_range("97:"), 100, "x"), (std::vector<int>{97, 98, 99}));
  EXPECT_THROW(frame_indices(parse_frame_range("0:200"), 100, "x"), Error);   // past the end
  EXPECT_THROW(frame_indices(parse_frame_range("5:5"), 100, "x"), Error);     // selects nothing
}

TEST_F(VideoTest, ImageFoldersPatternsAndViewsInStep) {
  fs::create_directories(dir_ / "seq");
  for (int i = 0; i < 6; ++i)
    cv::imwrite((dir_ / "seq" / fmt::format("img_{:03d}.png", i)).string(), cv::Mat(8, 8, CV_8UC3, cv::Scalar::all(10 * i)));
  // Folder and printf pattern of the same files, as two views, every 2nd frame from 1.
  MultiViewReader reader({dir_ / "seq", dir_ / "seq" / "img_%03d.png"}, parse_frame_range("1::2"));
  ASSERT_EQ(reader.views(), 2);
  EXPECT_EQ(reader.info(0).frame_count, 6);
  std::vector<cv::Mat> frames;
  std::vector<int> indices;
  int index = -1;
  while (reader.read(frames, index)) {
    indices.push_back(index);
    EXPECT_EQ(frames[0].at<cv::Vec3b>(0, 0)[0], 10 * index);
    EXPECT_EQ(frames[1].at<cv::Vec3b>(0, 0)[0], 10 * index);
  }
  EXPECT_EQ(indices, (std::vector<int>{1, 3, 5}));
  EXPECT_FALSE(reader.read(frames, index));   // stays at the end
  // A stop past the end clips, as a slice does.
  MultiViewReader clipped({dir_ / "seq"}, parse_frame_range("4:100"));
  int n = 0;
  while (clipped.read(frames, index)) ++n;
  EXPECT_EQ(n, 2);
  try {
    MultiViewReader empty({dir_ / "nothing_%03d.png"});
    FAIL();
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("no image files"));
  }
}

// An image of the folder that cannot be read is a frame that fails, with its reason: it neither
// vanishes from the sequence nor escapes as a filesystem_error (exit 3).
TEST_F(VideoTest, AnImageFolderWithASymbolicLinkLoopNamesIt) {
  fs::create_directories(dir_ / "seq");
  cv::imwrite((dir_ / "seq/img_000.png").string(), cv::Mat(8, 8, CV_8UC3, cv::Scalar::all(10)));
  fs::create_symlink("loop", dir_ / "seq/img_001.png");
  fs::create_symlink("img_001.png", dir_ / "seq/loop");
  MultiViewReader reader({dir_ / "seq"});
  EXPECT_EQ(reader.info(0).frame_count, 2);
  std::vector<cv::Mat> frames;
  int index = -1;
  EXPECT_TRUE(reader.read(frames, index));
  try {
    reader.read(frames, index);
    FAIL();
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("img_001.png: cannot be read (Too many levels of symbolic links)"));
  }
}

TEST(FramePattern, OnlyOneNumberConversionMakesAPattern) {
  const auto name = [](std::string_view text, int i) {
    const auto p = FramePattern::parse(text);
    return p ? p->name(i).string() : std::string("no pattern");
  };
  EXPECT_EQ(name("img_%03d.png", 7), "img_007.png");
  EXPECT_EQ(name("img_%d.png", 1234), "img_1234.png");
  EXPECT_EQ(name("a/%010d", 5), "a/0000000005");
  EXPECT_EQ(name("100%%/f%02d.jpg", 3), "100%/f03.jpg");
  // Anything else with a '%' is a plain name: never a printf format.
  for (const char* text : {"x/%s.png", "%n%n%n.mp4", "f%d_%d.png", "100%.png", "f%3d.png", "f%0d.png", "f%0123d.png",
                           "f%ld.png", "f%", "plain.png", "f%%.png"})
    EXPECT_EQ(name(text, 1), "no pattern") << text;
}

TEST_F(VideoTest, APathWithPercentSignsIsNoFormat) {
  // A printf conversion in a path once reached snprintf as its format (%s read, %n wrote memory).
  EXPECT_THAT(error_of(dir_ / "%s%s%s%n.png", 0), HasSubstr("%s%s%s%n.png: no such file"));
  EXPECT_THAT(error_of(dir_ / "%n%n.mp4", 0), HasSubstr("%n%n.mp4: no such file"));
  // Real files and folders named like formats, or like a pattern, open as what they are.
  const cv::Mat grey(8, 8, CV_8UC3, cv::Scalar::all(90));
  for (const char* file : {"file%s.png", "a%n.png", "b%04d.png"}) {
    cv::imwrite((dir_ / file).string(), grey);
    EXPECT_EQ(read_video_frame(dir_ / file, 0).at<cv::Vec3b>(0, 0)[0], 90) << file;
  }
  fs::create_directories(dir_ / "seq%s");
  cv::imwrite((dir_ / "seq%s" / "0.png").string(), grey);
  EXPECT_EQ(probe_video(dir_ / "seq%s").frame_count, 1);
  // A video whose name has a '%' opens as that file, not as OpenCV's or FFmpeg's image pattern.
  const fs::path video = dir_ / "v%s%d.avi";
  {
    cv::VideoWriter out(video.string(), cv::CAP_FFMPEG, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 10.0, {64, 48});
    ASSERT_TRUE(out.isOpened());
    for (int k = 0; k < 3; ++k) out.write(cv::Mat(48, 64, CV_8UC3, cv::Scalar::all(40 * k + 20)));
  }
  ASSERT_TRUE(fs::is_regular_file(video));
  EXPECT_EQ(probe_video(video).frame_count, 3);
  EXPECT_NEAR(cv::mean(read_video_frame(video, 2))[0], 100, 3.0);
}

TEST_F(VideoTest, RefusesDevicesAndFifosAsVideos) {
  EXPECT_EQ(error_of("/dev/zero", 0), "/dev/zero: is a device, not a video or image file");
  ASSERT_EQ(::mkfifo((dir_ / "fifo.mp4").c_str(), 0600), 0);
  EXPECT_THAT(error_of(dir_ / "fifo.mp4", 0), HasSubstr("fifo.mp4: is a FIFO, not a video or image file"));
}

TEST_F(VideoTest, TruncatedVideoNamesTheFileAndFrame) {
  const fs::path video = dir_ / "long.avi";
  {
    cv::VideoWriter out(video.string(), cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 10.0, {64, 48});
    ASSERT_TRUE(out.isOpened());
    cv::RNG rng(3);
    for (int i = 0; i < 40; ++i) {
      cv::Mat f(48, 64, CV_8UC3);
      rng.fill(f, cv::RNG::UNIFORM, cv::Scalar::all(0), cv::Scalar::all(255));   // noise: big frames
      out.write(f);
    }
  }
  const fs::path cut = dir_ / "cut.avi";
  fs::copy_file(video, cut);
  fs::resize_file(cut, fs::file_size(video) / 2);
  try {
    MultiViewReader reader({cut});
    std::vector<cv::Mat> frames;
    int index = 0, n = 0;
    while (reader.read(frames, index)) ++n;
    ADD_FAILURE() << "read " << n << " frames of a truncated file without an error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr(cut.string()));
    EXPECT_THAT(e.what(), HasSubstr("truncated"));
  }
}

TEST(SharedVideo, Pose2SimFramesHaveTheirDocumentedSizes) {
  const fs::path dir = fs::path(HYPOTRACK_SHARED_DATA) / "video/pose2sim_single";
  if (!fs::exists(dir / "cam01.mp4")) GTEST_SKIP() << "no shared data at " << dir;
  EXPECT_EQ(read_video_frame(dir / "cam01.mp4", 2).size(), cv::Size(1080, 1920));
  EXPECT_EQ(probe_video(dir / "cam02.mp4").width, 1080);  // VP9
  EXPECT_EQ(probe_video(dir / "cam03.mp4").width, 1088);
}

}  // namespace
}  // namespace hypotrack
