// A view that never shows the person is refused with one line; a view that loses the person
// mid-sequence is left out with a warning (stderr, frames.jsonl, summary.json) and the others track on.
#include <gtest/gtest.h>

#include <opencv2/videoio.hpp>

#include "sequence_cli_fixture.hpp"

namespace hypotrack::cli_test {
namespace {

// `video` rewritten to `out` with every frame from `from` on replaced by frame 0 (an empty frame).
void empty_from(const std::filesystem::path& video, int from, const std::filesystem::path& out) {
  cv::VideoCapture in(video.string());
  ASSERT_TRUE(in.isOpened()) << video;
  std::vector<cv::Mat> frames;
  for (cv::Mat f; in.read(f);) frames.push_back(f.clone());
  ASSERT_FALSE(frames.empty());
  cv::VideoWriter writer(out.string(), cv::VideoWriter::fourcc('m', 'p', '4', 'v'), 30.0, frames[0].size());
  ASSERT_TRUE(writer.isOpened()) << out;
  for (std::size_t k = 0; k < frames.size(); ++k) writer.write(static_cast<int>(k) >= from ? frames[0] : frames[k]);
}

class LostViewCli : public SequenceCliTest<2, 4> {
protected:
  static void SetUpTestSuite() { make_sequence("hypotrack_lost_view_cli"); }
  std::string args(const std::filesystem::path& second_video, const std::filesystem::path& out) const {
    return fmt::format("track --video {} {} --calib {} --init-bvh {}:0 --frames {}:{} --empty-frames {} --backend embree "
                       "--keypoints none --work-size 80x60 --no-overlays --json --out {}",
                       quoted(seq_->videos[0]), quoted(second_video), quoted(seq_->calib), quoted(seq_->truth),
                       seq_->empty_frames, seq_->empty_frames + seq_->frames, seq_->empty_frames, quoted(out));
  }
};

TEST_F(LostViewCli, AViewThatNeverShowsThePersonIsRefused) {
  const auto video = dir_ / "cam2_empty.mp4";
  empty_from(seq_->videos[1], 0, video);
  const auto out = dir_ / "out";
  const auto r = run(args(video, out));
  EXPECT_NE(r.rc, 0);
  EXPECT_NE(r.err.find("the person is not visible in camera 2 ('cam2') at the initial pose"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("temporal median"), std::string::npos) << "the background had empty frames: " << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << "one line: " << r.err;
  EXPECT_FALSE(std::filesystem::exists(out));
}

TEST_F(LostViewCli, AViewThatLosesThePersonIsLeftOutWithAWarning) {
  const int lost_from = seq_->empty_frames + 2;   // the third tracked frame on
  const auto video = dir_ / "cam2_lost.mp4";
  empty_from(seq_->videos[1], lost_from, video);
  const auto out = dir_ / "out";
  const auto r = run(args(video, out));
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_NE(r.err.find(fmt::format("track: warning: frame {}: camera 2 ('cam2') has lost the person", lost_from)),
            std::string::npos)
      << r.err;
  EXPECT_EQ(r.err.find("warning: frame " + std::to_string(lost_from + 1)), std::string::npos) << "warned once: " << r.err;
  const auto lines = track_test::read_jsonl(out / "frames.jsonl");
  ASSERT_EQ(static_cast<int>(lines.size()), seq_->frames);
  for (const auto& line : lines) {
    const bool lost = line["frame"].get<int>() >= lost_from;
    EXPECT_EQ(line["views"], lost ? 1 : 2) << line["frame"];
    EXPECT_EQ(line["lost_views"], lost ? nlohmann::json::array({"cam2"}) : nlohmann::json::array()) << line["frame"];
    EXPECT_EQ(line["view_foreground"].size(), 2u);
    EXPECT_GT(line["view_foreground"][0].get<double>(), 0.5) << "camera 1 always sees the person";
  }
  const auto summary = nlohmann::json::parse(r.out);
  ASSERT_EQ(summary["lost_views"].size(), 1u);
  EXPECT_EQ(summary["lost_views"][0]["view"], "cam2");
  EXPECT_EQ(summary["lost_views"][0]["frames"], nlohmann::json::array({lost_from, lost_from + 1}));
  // The track goes on from camera 1 alone: the lost frames stay near the walk (monocular, so less close).
  const auto errors = track_test::errors_mm(out / "frames.jsonl", seq_->truth);
  for (std::size_t k = 0; k < errors.size(); ++k) {
    std::cout << "frame " << k << " MPJPE " << errors[k] << " mm\n";
    EXPECT_LT(errors[k], 200.0) << k;   // one view from frame 2 on (110-140 mm); a lost track is metres off
  }
}

}  // namespace
}  // namespace hypotrack::cli_test
