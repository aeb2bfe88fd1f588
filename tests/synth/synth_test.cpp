// The synth pipeline end to end on a tiny scene: outputs, frame ranges, MP4 read-back and
// byte-identical output for a seed.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <opencv2/videoio.hpp>
#include <sstream>

#include "hypotrack/io/bvh.hpp"
#include "hypotrack/io/calibration.hpp"
#include "hypotrack/synth/frame_range.hpp"
#include "hypotrack/synth/synth.hpp"
#include "hypotrack/util/error.hpp"

namespace hypotrack {
namespace {

const std::filesystem::path kData = HYPOTRACK_DATA_DIR;

std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(FrameRange, ParsesHalfOpenSlices) {
  const FrameRange r = parse_frame_range("10:20:3");
  EXPECT_EQ(frame_indices(r, 100, "x"), (std::vector<int>{10, 13, 16, 19}));
  EXPECT_EQ(frame_indices(parse_frame_range("5:8"), 100, "x"), (std::vector<int>{5, 6, 7}));
  EXPECT_EQ(frame_indices(parse_frame_range("97:"), 100, "x"), (std::vector<int>{97, 98, 99}));
  EXPECT_THROW(parse_frame_range("5"), Error);
  EXPECT_THROW(parse_frame_range("5:3"), Error);
  EXPECT_THROW(parse_frame_range("0:10:0"), Error);
  EXPECT_THROW(parse_frame_range("a:10"), Error);
  EXPECT_THROW(frame_indices(parse_frame_range("0:200"), 100, "x"), Error);
}

class SynthRun : public ::testing::Test {
protected:
  std::filesystem::path dir = std::filesystem::temp_directory_path() / ("hypotrack_synth_" + std::to_string(::getpid()));
  void SetUp() override { std::filesystem::create_directories(dir); }
  void TearDown() override { std::filesystem::remove_all(dir); }

  SynthOptions tiny(const std::string& out) const {
    SynthOptions o;
    o.bvh = kData / "mocap" / "cmu_01_01_forward_jumps.bvh";
    o.out = dir / out;
    o.frames = "100:106:2";
    o.cameras = 2;
    o.width = 80;
    o.height = 60;
    o.seed = 7;
    o.noise = 3.0;
    o.png = true;
    o.empty_frames = 1;
    return o;
  }
};

TEST_F(SynthRun, WritesTheContractedOutputs) {
  const SynthSummary s = run_synth(tiny("a"));
  const auto out = dir / "a";
  EXPECT_EQ(s.frames, 4);   // one empty, then 100, 102, 104
  EXPECT_EQ(s.cameras, 2);
  EXPECT_NEAR(s.fps_video, 60.0, 0.01);   // 120 Hz at step 2
  for (int c = 1; c <= 2; ++c) {
    cv::VideoCapture video((out / ("cam" + std::to_string(c) + ".mp4")).string());
    ASSERT_TRUE(video.isOpened());
    int n = 0;
    cv::Mat f;
    while (video.read(f)) {
      EXPECT_EQ(f.cols, 80);
      ++n;
    }
    EXPECT_EQ(n, 4);
    for (int k = 0; k < 4; ++k) {
      const auto name = cv::format("%06d.png", k);
      EXPECT_TRUE(std::filesystem::exists(out / ("cam" + std::to_string(c)) / name));
      EXPECT_TRUE(std::filesystem::exists(out / "masks" / ("cam" + std::to_string(c)) / name));
    }
  }
  const BvhFile truth = read_bvh(out / "truth.bvh");
  EXPECT_EQ(truth.motion.frame_count, 4);
  EXPECT_NEAR(truth.motion.frame_time, 2.0 / 120.0, 1e-6);
  EXPECT_EQ(read_calibration(out / "calib.yaml").size(), 2u);
  std::ifstream markers(out / "markers.jsonl");
  std::string line;
  int lines = 0;
  while (std::getline(markers, line)) ++lines;
  EXPECT_EQ(lines, 3);   // not the empty frame
  EXPECT_TRUE(std::filesystem::exists(out / "subject.json"));
  EXPECT_TRUE(std::filesystem::exists(out / "summary.json"));
}

TEST_F(SynthRun, SameSeedGivesIdenticalBytes) {
  run_synth(tiny("a"));
  run_synth(tiny("b"));
  int files = 0;
  for (const auto& e : std::filesystem::recursive_directory_iterator(dir / "a")) {
    if (!e.is_regular_file()) continue;
    const auto rel = std::filesystem::relative(e.path(), dir / "a");
    EXPECT_EQ(slurp(e.path()), slurp(dir / "b" / rel)) << rel;
    ++files;
  }
  EXPECT_GT(files, 20);
  SynthOptions other = tiny("c");
  other.seed = 8;
  run_synth(other);
  EXPECT_NE(slurp(dir / "a" / "subject.json"), slurp(dir / "c" / "subject.json"));
}

TEST_F(SynthRun, BadOptionsAreErrorsWithoutOutput) {
  SynthOptions o = tiny("bad");
  o.frames = "0:99999";
  EXPECT_THROW(run_synth(o), Error);
  EXPECT_FALSE(std::filesystem::exists(dir / "bad"));
  o = tiny("bad");
  o.shape = "no-such-target=0.5";
  EXPECT_THROW(run_synth(o), Error);
  EXPECT_FALSE(std::filesystem::exists(dir / "bad"));
}

}  // namespace
}  // namespace hypotrack
