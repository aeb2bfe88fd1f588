// A corrupt frame in the middle of a real MP4: the synthetic walk's videos (FFmpeg's MPEG-4
// encoder through OpenCV), with one frame's bytes in the file overwritten, found through the
// file's own sample tables (stsz, stsc, stco). FFmpeg then cannot decode that frame ("header
// damaged") and goes on with the next; or with 32 bytes in the middle of a frame overwritten, which
// FFmpeg decodes with errors and conceals. The reader reports either by index; `track` stops
// cleanly or predicts through it, as --on-bad-frame says.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <optional>

#include "hypotrack/io/frames.hpp"
#include "hypotrack/track/track_output.hpp"
#include "hypotrack/util/error.hpp"
#include "synthetic_sequence.hpp"

namespace hypotrack::track_test {
namespace {

std::uint32_t be32(const std::string& b, std::size_t at) {
  return std::uint32_t{static_cast<std::uint8_t>(b[at])} << 24 | std::uint32_t{static_cast<std::uint8_t>(b[at + 1])} << 16 |
         std::uint32_t{static_cast<std::uint8_t>(b[at + 2])} << 8 | std::uint32_t{static_cast<std::uint8_t>(b[at + 3])};
}

// The payload [begin, end) of the first box on `path` (e.g. {"moov", "trak", ..., "stsz"}).
std::optional<std::pair<std::size_t, std::size_t>> find_box(const std::string& b, std::vector<std::string> path,
                                                            std::size_t begin, std::size_t end) {
  for (std::size_t at = begin; at + 8 <= end;) {
    const std::size_t size = be32(b, at);
    if (size < 8 || at + size > end) return std::nullopt;   // 64-bit and open-ended boxes: not written here
    if (b.compare(at + 4, 4, path.front()) == 0) {
      if (path.size() == 1) return std::make_pair(at + 8, at + size);
      return find_box(b, {path.begin() + 1, path.end()}, at + 8, at + size);
    }
    at += size;
  }
  return std::nullopt;
}

// Byte offset and size of sample (frame) `k` of the file's first track.
std::pair<std::size_t, std::size_t> sample_bytes(const std::string& b, std::size_t k) {
  const std::vector<std::string> stbl = {"moov", "trak", "mdia", "minf", "stbl"};
  auto table = [&](const char* name) {
    auto p = stbl;
    p.emplace_back(name);
    const auto box = find_box(b, p, 0, b.size());
    if (!box) throw std::runtime_error(std::string("no ") + name + " box");
    return box->first;
  };
  const std::size_t stsz = table("stsz"), stsc = table("stsc"), stco = table("stco");
  const std::uint32_t fixed = be32(b, stsz + 4), count = be32(b, stsz + 8);
  const auto size_of = [&](std::size_t s) { return fixed ? fixed : be32(b, stsz + 12 + 4 * s); };
  const std::uint32_t chunks = be32(b, stco + 4), runs = be32(b, stsc + 4);
  std::size_t sample = 0;
  for (std::uint32_t c = 0; c < chunks && sample < count; ++c) {
    std::uint32_t per_chunk = 0;   // from the last stsc run starting at or before chunk c + 1
    for (std::uint32_t r = 0; r < runs && be32(b, stsc + 8 + 12 * r) <= c + 1; ++r) per_chunk = be32(b, stsc + 12 + 12 * r);
    std::size_t offset = be32(b, stco + 8 + 4 * c);
    for (std::uint32_t i = 0; i < per_chunk && sample < count; ++i, ++sample) {
      if (sample == k) return {offset, size_of(sample)};
      offset += size_of(sample);
    }
  }
  throw std::runtime_error("no such sample");
}

// Overwrites `count` bytes of frame `k` of an MP4 from `at` (a fraction of the frame's size) with
// `fill(i)`.
void overwrite_frame(const std::filesystem::path& mp4, int k, double at, std::size_t count,
                     const std::function<char(std::size_t)>& fill) {
  std::ostringstream read;
  read << std::ifstream(mp4, std::ios::binary).rdbuf();
  std::string bytes = read.str();
  const auto [offset, size] = sample_bytes(bytes, static_cast<std::size_t>(k));
  const auto from = offset + static_cast<std::size_t>(at * static_cast<double>(size));
  ASSERT_LE(from + count, offset + size);
  ASSERT_LE(offset + size, bytes.size());
  for (std::size_t i = 0; i < count; ++i) bytes[from + i] = fill(i);
  std::ofstream(mp4, std::ios::binary | std::ios::trunc) << bytes;
}

// Frame `k` of an MP4 all zeros: FFmpeg cannot decode it at all ("header damaged").
void corrupt_frame(const std::filesystem::path& mp4, int k) {
  std::ostringstream read;
  read << std::ifstream(mp4, std::ios::binary).rdbuf();
  const auto size = sample_bytes(read.str(), static_cast<std::size_t>(k)).second;
  overwrite_frame(mp4, k, 0.0, size, [](std::size_t) { return '\0'; });
}

// 32 pseudo-random bytes in the middle of frame `k`: FFmpeg decodes it with errors ("Error at
// MB: ..."), conceals the damage and returns a frame, as from a disk or transfer error in mdat.
void damage_frame(const std::filesystem::path& mp4, int k) {
  std::uint32_t x = 2463534242u;
  overwrite_frame(mp4, k, 0.5, 32, [&](std::size_t) {
    x ^= x << 13, x ^= x >> 17, x ^= x << 5;   // xorshift32
    return static_cast<char>(x & 0xff);
  });
}

class CorruptFrameTest : public ::testing::Test {
protected:
  static void SetUpTestSuite() {
    root_ = new std::filesystem::path(std::filesystem::temp_directory_path() /
                                      ("hypotrack_corrupt_frame_test_" + std::to_string(::getpid())));
    seq_ = new SyntheticSequence(make_synthetic_sequence(*root_ / "seq", 2, 5));
    bad_ = seq_->empty_frames + 2;   // the middle tracked frame
    std::filesystem::create_directories(*root_ / "clean");
    std::filesystem::copy_file(seq_->videos[0], *root_ / "clean" / "cam1.mp4");
    std::filesystem::create_directories(*root_ / "damaged");
    std::filesystem::copy_file(seq_->videos[0], damaged_video());
    damage_frame(damaged_video(), bad_);
    corrupt_frame(seq_->videos[0], bad_);
  }
  static std::filesystem::path damaged_video() { return *root_ / "damaged" / "cam1.mp4"; }
  // The indices of the frames `reader` leaves empty, and of those it says were decoded with errors.
  static std::pair<std::vector<int>, std::vector<int>> corrupt_frames(const std::filesystem::path& video) {
    VideoReader reader(video);
    std::pair<std::vector<int>, std::vector<int>> out;
    for (cv::Mat frame; reader.read(frame);) {
      if (frame.empty()) out.first.push_back(reader.next_index() - 1);
      if (reader.damaged()) out.second.push_back(reader.next_index() - 1);
    }
    return out;
  }
  static void TearDownTestSuite() {
    std::filesystem::remove_all(*root_);
    delete seq_;
    delete root_;
  }
  static TrackJob job(const std::string& out, const std::string& on_bad_frame) {
    TrackJob j = sequence_job(*seq_, *root_ / out);
    j.options.scale = 0.5;
    j.on_bad_frame = on_bad_frame;
    return j;
  }
  static std::filesystem::path* root_;
  static SyntheticSequence* seq_;
  static int bad_;
};
std::filesystem::path* CorruptFrameTest::root_ = nullptr;
SyntheticSequence* CorruptFrameTest::seq_ = nullptr;
int CorruptFrameTest::bad_ = 0;

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST_F(CorruptFrameTest, ReaderReportsTheFrameAndReadsOn) {
  VideoReader reader(seq_->videos[0]);
  const int count = reader.info().frame_count;
  ASSERT_EQ(count, seq_->empty_frames + seq_->frames);
  cv::Mat frame;
  std::vector<int> empty;
  int read = 0;
  while (reader.read(frame)) {
    if (frame.empty()) empty.push_back(reader.next_index() - 1);
    ++read;
  }
  EXPECT_EQ(read, count);
  EXPECT_EQ(empty, std::vector<int>{bad_});

  const std::string video = seq_->videos[0].string();
  EXPECT_EQ(error_of([&] { read_video_frame(seq_->videos[0], bad_); }),
            fmt::format("{}: frame {}: cannot decode (a corrupt frame)", video, bad_));
  EXPECT_FALSE(read_video_frame(seq_->videos[0], bad_ + 1).empty());
  MultiViewReader strict(seq_->videos);
  std::vector<cv::Mat> frames;
  int index = 0;
  EXPECT_EQ(error_of([&] {
              while (strict.read(frames, index)) {
              }
            }),
            fmt::format("{}: frame {}: cannot decode (a corrupt frame; later frames decode)", video, bad_));
}

TEST_F(CorruptFrameTest, TrackStopsCleanly) {
  const TrackJob j = job("stop", "stop");
  EXPECT_EQ(error_of([&] { run_track(j); }),
            fmt::format("{}: frame {}: cannot decode (a corrupt frame; later frames decode)", seq_->videos[0].string(), bad_));
  EXPECT_FALSE(std::filesystem::exists(j.out));
  for (const auto& e : std::filesystem::directory_iterator(*root_))
    EXPECT_EQ(e.path().filename().string().find(".stop"), std::string::npos) << "left behind: " << e.path();
}

// Predicted through: every frame is in the output, the corrupt one marked; the frames before it
// are those of the uncorrupted video, exactly, and the predicted pose is the last frame's
// extrapolated. After it, FFmpeg's concealment garbles the frames up to the next key frame, so
// the track there is not compared.
TEST_F(CorruptFrameTest, TrackPredictsThroughIt) {
  TrackJob clean = job("clean_track", "stop");
  clean.videos[0] = *root_ / "clean" / "cam1.mp4";
  run_track(clean);
  const TrackJob j = job("predict", "predict");
  testing::internal::CaptureStderr();
  const nlohmann::json summary = run_track(j);
  const std::string err = testing::internal::GetCapturedStderr();
  EXPECT_NE(err.find(fmt::format("{}: frame {}: cannot decode (a corrupt frame); predicted", seq_->videos[0].string(), bad_)),
            std::string::npos)
      << err;
  EXPECT_EQ(summary["frames"], seq_->frames);
  ASSERT_EQ(summary["corrupt_frames"].size(), 1u);
  EXPECT_EQ(summary["corrupt_frames"][0]["frame"], bad_);
  const auto lines = read_jsonl(j.out / "frames.jsonl");
  ASSERT_EQ(static_cast<int>(lines.size()), seq_->frames);
  EXPECT_EQ(lines[2]["frame"], bad_);
  EXPECT_EQ(lines[2]["termination"], "predicted (corrupt frame)");
  const auto reference = read_jsonl(clean.out / "frames.jsonl");
  ASSERT_EQ(reference.size(), lines.size());
  for (std::size_t k = 0; static_cast<int>(k) + seq_->empty_frames < bad_; ++k) EXPECT_EQ(lines[k]["dofs"], reference[k]["dofs"]) << k;
  // The predicted pose moves on at the last frame's velocity: every DOF by its last move (up to
  // whole turns, which wrapping into the limits may add), or less, towards it, where a limit stops it.
  const auto predicted = static_cast<std::size_t>(bad_ - seq_->empty_frames);
  ASSERT_GE(predicted, 2u);
  const auto& d0 = lines[predicted - 2]["dofs"];
  const auto& d1 = lines[predicted - 1]["dofs"];
  const auto& p = lines[predicted]["dofs"];
  ASSERT_EQ(p.size(), d1.size());
  int extrapolated = 0;
  for (const auto& [d, value] : p.items()) {
    const double velocity = d1.at(d).get<double>() - d0.at(d).get<double>(), moved = value.get<double>() - d1.at(d).get<double>();
    if (std::abs(std::remainder(moved - velocity, 360.0)) < 1e-6) {
      ++extrapolated;
      continue;
    }
    EXPECT_GE(moved * velocity, 0.0) << "DOF " << d << " moved against its velocity";
    EXPECT_LT(std::abs(moved), std::abs(velocity)) << "DOF " << d;
  }
  EXPECT_GT(extrapolated, 0);
}

// A frame FFmpeg decodes with errors (VideoCapture returns its concealed picture as if intact) is
// a corrupt frame too: the reader leaves it empty and says why, the intact video has none, and
// `track --on-bad-frame predict` lists it in corrupt_frames.
TEST_F(CorruptFrameTest, FramesDecodedWithErrorsAreCorrupt) {
  using Frames = std::vector<int>;
  EXPECT_EQ(corrupt_frames(damaged_video()), std::make_pair(Frames{bad_}, Frames{bad_}));
  EXPECT_EQ(corrupt_frames(*root_ / "clean" / "cam1.mp4"), std::make_pair(Frames{}, Frames{}));
  EXPECT_EQ(corrupt_frames(seq_->videos[0]), std::make_pair(Frames{bad_}, Frames{}));   // not decoded at all

  EXPECT_EQ(error_of([&] { read_video_frame(damaged_video(), bad_); }),
            fmt::format("{}: frame {}: decoded with errors (a corrupt frame)", damaged_video().string(), bad_));
  MultiViewReader strict({damaged_video()});
  std::vector<cv::Mat> frames;
  int index = 0;
  EXPECT_EQ(error_of([&] {
              while (strict.read(frames, index)) {
              }
            }),
            fmt::format("{}: frame {}: decoded with errors (a corrupt frame; FFmpeg concealed the damage)",
                        damaged_video().string(), bad_));

  TrackJob j = job("damaged_predict", "predict");
  j.videos[0] = damaged_video();
  testing::internal::CaptureStderr();
  const nlohmann::json summary = run_track(j);
  testing::internal::GetCapturedStderr();
  ASSERT_EQ(summary["corrupt_frames"].size(), 1u) << summary["corrupt_frames"];
  EXPECT_EQ(summary["corrupt_frames"][0]["frame"], bad_);
  EXPECT_EQ(summary["corrupt_frames"][0]["video"], damaged_video().string());
}

TEST_F(CorruptFrameTest, UnknownPolicyIsAnError) {
  EXPECT_EQ(error_of([&] { run_track(job("x", "skip")); }), "on-bad-frame: 'skip' is not one of stop, predict");
}

}  // namespace
}  // namespace hypotrack::track_test
