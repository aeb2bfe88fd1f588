#include "hypotrack/io/bvh.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <unistd.h>

#include "hypotrack/util/error.hpp"

namespace hypotrack {
namespace {

using testing::HasSubstr;
using testing::StartsWith;

// Two joints and an End Site; the root has all six channels, the child a rotation subset in its
// own order. Line numbers below refer to this text.
constexpr const char* kSmall =
    "HIERARCHY\n"                                                                    // 1
    "ROOT Hips\n"                                                                    // 2
    "{\n"                                                                            // 3
    "\tOFFSET 0 0 0\n"                                                               // 4
    "\tCHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation\n"     // 5
    "\tJOINT Leg\n"                                                                  // 6
    "\t{\n"                                                                          // 7
    "\t\tOFFSET 0 -10 0\n"                                                           // 8
    "\t\tCHANNELS 2 Xrotation Zrotation\n"                                           // 9
    "\t\tEnd Site\n"                                                                 // 10
    "\t\t{\n"                                                                        // 11
    "\t\t\tOFFSET 0 -5 1\n"                                                          // 12
    "\t\t}\n"                                                                        // 13
    "\t}\n"                                                                          // 14
    "}\n"                                                                            // 15
    "MOTION\n"                                                                       // 16
    "Frames: 2\n"                                                                    // 17
    "Frame Time: 0.0333333\n"                                                        // 18
    "1 2 3 10 20 30 40 50\n"                                                         // 19
    "-1.5 2e1 +3 0 0 0 .5 -.25\n";                                                   // 20

std::string replace(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return text.replace(at, from.size(), to);
}

// The Error message parse_bvh gives for `text`, or "" when it parses.
std::string parse_error(const std::string& text) {
  try {
    parse_bvh(text, "bad.bvh");
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(ParseBvh, ReadsHierarchyChannelsAndMotion) {
  const auto bvh = parse_bvh(kSmall, "small.bvh");
  const auto& s = bvh.skeleton;
  ASSERT_EQ(s.joints.size(), 2u);
  EXPECT_EQ(s.joints[0].name, "Hips");
  EXPECT_EQ(s.joints[0].parent, -1);
  EXPECT_EQ(s.joints[1].name, "Leg");
  EXPECT_EQ(s.joints[1].parent, 0);
  EXPECT_EQ(s.joints[1].offset, glm::dvec3(0, -10, 0));
  EXPECT_EQ(s.joints[1].channels, (std::vector<Channel>{Channel::Xrotation, Channel::Zrotation}));
  EXPECT_EQ(s.joints[1].first_channel, 6);
  ASSERT_TRUE(s.joints[1].end_site);
  EXPECT_EQ(*s.joints[1].end_site, glm::dvec3(0, -5, 1));
  EXPECT_FALSE(s.joints[0].end_site);
  EXPECT_EQ(s.channel_count, 8);
  EXPECT_EQ(bvh.motion.channel_count, 8);
  EXPECT_EQ(bvh.motion.frame_count, 2);
  EXPECT_DOUBLE_EQ(bvh.motion.frame_time, 0.0333333);
  EXPECT_EQ(bvh.motion.frame(1)[0], -1.5);
  EXPECT_EQ(bvh.motion.frame(1)[1], 20.0);
  EXPECT_EQ(bvh.motion.frame(1)[2], 3.0);
  EXPECT_EQ(bvh.motion.frame(1)[6], 0.5);
  EXPECT_EQ(bvh.motion.frame(1)[7], -0.25);
}

TEST(ParseBvh, AcceptsCrlfBlanksBomAndBracesOnNameLines) {
  std::string crlf;
  for (char c : std::string(kSmall)) {
    if (c == '\n') crlf += "  \r";
    crlf += c;
  }
  const auto a = parse_bvh(kSmall, "a.bvh");
  const auto b = parse_bvh("\xEF\xBB\xBF" + crlf + "\r\n\r\n", "b.bvh");
  EXPECT_EQ(a.motion.values, b.motion.values);
  EXPECT_EQ(b.skeleton.joints[1].name, "Leg");
  // "JOINT Leg {" and "} }" on one line read the same.
  const auto c = parse_bvh(replace(replace(kSmall, "Leg\n\t{", "Leg {"), "\t\t}\n\t}", "} }"), "c.bvh");
  EXPECT_EQ(c.skeleton.joints.size(), 2u);
  EXPECT_EQ(c.motion.values, a.motion.values);
}

std::string without_motion(const std::string& text) {
  return replace(replace(replace(text, "Frames: 2", "Frames: 0"), "1 2 3 10 20 30 40 50\n", ""),
                 "-1.5 2e1 +3 0 0 0 .5 -.25\n", "");
}

TEST(ParseBvh, ZeroFramesAndZeroChannels) {
  const auto bvh = parse_bvh(without_motion(kSmall), "zero.bvh");
  EXPECT_EQ(bvh.motion.frame_count, 0);
  EXPECT_TRUE(bvh.motion.values.empty());
  const auto none = parse_bvh(without_motion(replace(kSmall, "CHANNELS 2 Xrotation Zrotation", "CHANNELS 0")), "n.bvh");
  EXPECT_EQ(none.skeleton.channel_count, 6);
  EXPECT_TRUE(none.skeleton.joints[1].channels.empty());
}

// ---- malformed input: one test per case, each naming file and line ------------------------

TEST(ParseBvhErrors, TruncatedInHierarchy) {
  const std::string text(kSmall);
  const auto cut = text.substr(0, text.find("\t\tEnd Site"));
  EXPECT_THAT(parse_error(cut), StartsWith("bad.bvh:9: truncated file"));
}

TEST(ParseBvhErrors, TruncatedBeforeMotionHeader) {
  const std::string text(kSmall);
  EXPECT_THAT(parse_error(text.substr(0, text.find("Frame Time"))), StartsWith("bad.bvh:17: truncated file"));
}

TEST(ParseBvhErrors, TruncatedInMotion) {
  // A frame cut mid-line: that line has too few values.
  const std::string text(kSmall);
  EXPECT_EQ(parse_error(text.substr(0, text.size() - 8)),
            "bad.bvh:20: wrong number of values: 6 instead of 8 (truncated?)");
}

TEST(ParseBvhErrors, WrongNumberOfValuesOnAMotionLine) {
  EXPECT_EQ(parse_error(replace(kSmall, "1 2 3 10 20 30 40 50", "1 2 3 10 20 30 40")),
            "bad.bvh:19: wrong number of values: 7 instead of 8 (truncated?)");
  EXPECT_EQ(parse_error(replace(kSmall, "1 2 3 10 20 30 40 50", "1 2 3 10 20 30 40 50 60")),
            "bad.bvh:19: wrong number of values: more than the 8 channels");
}

TEST(ParseBvhErrors, UnknownChannel) {
  EXPECT_EQ(parse_error(replace(kSmall, "2 Xrotation Zrotation", "2 Xrotation Wrotation")),
            "bad.bvh:9: unknown channel 'Wrotation'");
  EXPECT_EQ(parse_error(replace(kSmall, "2 Xrotation Zrotation", "2 Xrotation Xrotation")),
            "bad.bvh:9: channel 'Xrotation' listed twice");
  EXPECT_THAT(parse_error(replace(kSmall, "CHANNELS 2", "CHANNELS 7")), StartsWith("bad.bvh:9: bad channel count"));
}

TEST(ParseBvhErrors, UnbalancedBraces) {
  // One '}' too many: the hierarchy closes early, the extra one is reported where it stands.
  EXPECT_EQ(parse_error(replace(kSmall, "\t}\n}\n", "\t}\n}\n}\n")),
            "bad.bvh:16: unbalanced braces: '}' without a matching '{'");
  // One '}' missing: MOTION comes while a joint is still open.
  EXPECT_THAT(parse_error(replace(kSmall, "\t}\n}\n", "\t}\n")),
              StartsWith("bad.bvh:15: unbalanced braces: MOTION reached while expecting"));
  // A '{' missing after a joint name.
  EXPECT_EQ(parse_error(replace(kSmall, "Leg\n\t{", "Leg\n")), "bad.bvh:8: expected '{', found 'OFFSET'");
}

TEST(ParseBvhErrors, NonNumericValue) {
  EXPECT_EQ(parse_error(replace(kSmall, "40 50\n", "40 5O\n")), "bad.bvh:19: non-numeric value '5O'");
  EXPECT_EQ(parse_error(replace(kSmall, "OFFSET 0 -10 0", "OFFSET 0 -10 zero")), "bad.bvh:8: non-numeric value 'zero'");
  EXPECT_EQ(parse_error(replace(kSmall, "40 50\n", "40 1,5\n")), "bad.bvh:19: non-numeric value '1,5'");
}

TEST(ParseBvhErrors, NonFiniteValue) {
  EXPECT_EQ(parse_error(replace(kSmall, "40 50\n", "40 nan\n")), "bad.bvh:19: non-finite value 'nan'");
  EXPECT_EQ(parse_error(replace(kSmall, ".5 -.25", ".5 -inf")), "bad.bvh:20: non-finite value '-inf'");
  EXPECT_EQ(parse_error(replace(kSmall, "OFFSET 0 -5 1", "OFFSET 0 -5 1e999")), "bad.bvh:12: value out of range: '1e999'");
}

TEST(ParseBvhErrors, FramesCountMismatch) {
  EXPECT_EQ(parse_error(replace(kSmall, "Frames: 2", "Frames: 3")),
            "bad.bvh:20: frame count mismatch: Frames says 3 but the file has 2 motion lines (truncated?)");
  EXPECT_EQ(parse_error(replace(kSmall, "Frames: 2", "Frames: 1")),
            "bad.bvh:20: frame count mismatch: Frames says 1 but more motion lines follow");
  EXPECT_EQ(parse_error(replace(kSmall, "Frames: 2", "Frames: two")), "bad.bvh:17: bad frame count 'two'");
}

TEST(ParseBvhErrors, BadHeaderAndFrameTime) {
  EXPECT_EQ(parse_error(replace(kSmall, "HIERARCHY", "HIERARCHIES")), "bad.bvh:1: expected 'HIERARCHY', found 'HIERARCHIES'");
  EXPECT_EQ(parse_error(replace(kSmall, "Frame Time: 0.0333333", "Frame Time: 0")),
            "bad.bvh:18: Frame Time must be positive");
  EXPECT_EQ(parse_error(replace(kSmall, "Frame Time: 0.0333333", "Frame Rate: 30")),
            "bad.bvh:18: expected 'Frame Time:', found 'Frame Rate: 30'");
  EXPECT_EQ(parse_error(replace(kSmall, "\t\tEnd Site", "\t\tEnd Sight")), "bad.bvh:10: expected 'Site', found 'Sight'");
  EXPECT_EQ(parse_error(""), "bad.bvh:1: truncated file: end of file while expecting 'HIERARCHY'");
}

TEST(ReadBvh, MissingFileNamesIt) {
  try {
    read_bvh("/nonexistent/x.bvh");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), "/nonexistent/x.bvh: no such file");
  }
}

// ---- write ------------------------------------------------------------------------------------

class TempDir {
public:
  TempDir() : path_(std::filesystem::temp_directory_path() / ("hypotrack_bvh_test_" + std::to_string(::getpid()))) {
    std::filesystem::create_directories(path_);
  }
  ~TempDir() { std::filesystem::remove_all(path_); }
  const std::filesystem::path& path() const { return path_; }

private:
  std::filesystem::path path_;
};

std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// read → write → read: every value within half a unit of the last written decimal, the
// hierarchy identical, and writing the re-read file again gives the same bytes.
void expect_round_trip(const BvhFile& original, const std::filesystem::path& dir, int precision) {
  const auto a = dir / "a.bvh", b = dir / "b.bvh";
  write_bvh(a, original, precision);
  const auto back = read_bvh(a);
  const double tolerance = 0.5 * std::pow(10.0, -precision) * (1 + 1e-9);
  ASSERT_EQ(back.skeleton.joints.size(), original.skeleton.joints.size());
  for (std::size_t j = 0; j < back.skeleton.joints.size(); ++j) {
    const auto &x = original.skeleton.joints[j], &y = back.skeleton.joints[j];
    EXPECT_EQ(x.name, y.name);
    EXPECT_EQ(x.parent, y.parent);
    EXPECT_EQ(x.channels, y.channels);
    EXPECT_EQ(x.first_channel, y.first_channel);
    EXPECT_EQ(x.end_site.has_value(), y.end_site.has_value());
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(x.offset[i], y.offset[i], tolerance);
  }
  EXPECT_EQ(back.motion.frame_count, original.motion.frame_count);
  EXPECT_EQ(back.motion.frame_time, original.motion.frame_time);
  ASSERT_EQ(back.motion.values.size(), original.motion.values.size());
  double worst = 0.0;
  for (std::size_t i = 0; i < back.motion.values.size(); ++i)
    worst = std::max(worst, std::abs(back.motion.values[i] - original.motion.values[i]));
  EXPECT_LE(worst, tolerance);
  write_bvh(b, back, precision);
  EXPECT_EQ(slurp(a), slurp(b));
}

TEST(WriteBvh, RoundTripsTheSmallFile) {
  TempDir dir;
  const auto bvh = parse_bvh(kSmall, "small.bvh");
  for (int precision : {0, 2, 6, 9}) expect_round_trip(bvh, dir.path(), precision);
  // Values already at the written precision come back exactly.
  write_bvh(dir.path() / "s.bvh", bvh, 6);
  EXPECT_EQ(read_bvh(dir.path() / "s.bvh").motion.values, bvh.motion.values);
}

TEST(WriteBvh, RoundTripsEverySharedFile) {
  const auto folder = std::filesystem::path(HYPOTRACK_SHARED_DATA) / "mocap" / "cmu";
  if (!std::filesystem::exists(folder)) GTEST_SKIP() << folder << " missing";
  TempDir dir;
  int files = 0;
  for (const char* name : {"cmu_131_01_start_walk_stop.bvh", "cmu_01_01_forward_jumps.bvh",
                           "cmu_60_12_salsa_lead_scaled.bvh", "cmu_02_01_walk_iclone.bvh"}) {
    SCOPED_TRACE(name);
    const auto original = read_bvh(folder / name);
    expect_round_trip(original, dir.path(), 6);
    // The files carry at most 6 decimals, so 6 reproduces every value exactly.
    EXPECT_EQ(read_bvh(dir.path() / "a.bvh").motion.values, original.motion.values);
    ++files;
  }
  EXPECT_EQ(files, 4);
}

TEST(WriteBvh, RefusesInconsistentInputAndLeavesNoFile) {
  TempDir dir;
  const auto target = dir.path() / "out.bvh";
  auto bvh = parse_bvh(kSmall, "small.bvh");
  bvh.motion.values.pop_back();
  EXPECT_THROW(write_bvh(target, bvh), Error);
  bvh = parse_bvh(kSmall, "small.bvh");
  bvh.motion.values[3] = std::nan("");
  EXPECT_THROW(write_bvh(target, bvh), Error);
  bvh = parse_bvh(kSmall, "small.bvh");
  EXPECT_THROW(write_bvh(target, bvh, 18), Error);
  bvh.skeleton.joints[1].first_channel = 5;
  EXPECT_THROW(write_bvh(target, bvh), Error);
  EXPECT_TRUE(std::filesystem::is_empty(dir.path()));
  EXPECT_THROW(write_bvh(dir.path() / "no" / "such" / "dir.bvh", parse_bvh(kSmall, "s.bvh")), Error);
  EXPECT_TRUE(std::filesystem::is_empty(dir.path()));
}

// The streaming overload (batch's finishing pass) writes what the in-memory one writes, and a
// non-finite value met half-way leaves no file.
TEST(WriteBvh, FramesFromASourceGiveTheSameFile) {
  TempDir dir;
  const auto bvh = parse_bvh(kSmall, "small.bvh");
  write_bvh(dir.path() / "whole.bvh", bvh, 6);
  std::vector<int> asked;
  write_bvh(dir.path() / "streamed.bvh", bvh, bvh.motion.frame_count, [&](int k, std::span<double> values) {
    asked.push_back(k);
    const auto frame = bvh.motion.frame(k);
    std::copy(frame.begin(), frame.end(), values.begin());
  });
  EXPECT_EQ(slurp(dir.path() / "streamed.bvh"), slurp(dir.path() / "whole.bvh"));
  EXPECT_EQ(asked.size(), static_cast<std::size_t>(bvh.motion.frame_count));
  EXPECT_TRUE(std::is_sorted(asked.begin(), asked.end()));
  const auto bad = dir.path() / "bad.bvh";
  EXPECT_THROW(write_bvh(bad, bvh, bvh.motion.frame_count,
                         [&](int k, std::span<double> values) { std::fill(values.begin(), values.end(), k == 1 ? NAN : 0.0); }),
               Error);
  EXPECT_FALSE(std::filesystem::exists(bad));
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir.path()), {}), 2);
}

TEST(WriteBvh, WritesNegativeZeroAsZero) {
  TempDir dir;
  auto bvh = parse_bvh(kSmall, "small.bvh");
  bvh.motion.values[0] = -1e-9;
  bvh.motion.values[1] = -0.5;
  write_bvh(dir.path() / "z.bvh", bvh, 3);
  EXPECT_THAT(slurp(dir.path() / "z.bvh"), HasSubstr("\n0.000 -0.500 3.000 "));
  write_bvh(dir.path() / "z.bvh", bvh, 0);
  EXPECT_THAT(slurp(dir.path() / "z.bvh"), HasSubstr("\n0 0 3 "));
}

// ---- transforms used by `bvh convert` -----------------------------------------------------

TEST(SelectFrames, RangeAndStep) {
  const auto bvh = parse_bvh(kSmall, "small.bvh");
  const auto one = select_frames(bvh, 1, 1, 1, "small.bvh");
  EXPECT_EQ(one.motion.frame_count, 1);
  EXPECT_EQ(one.motion.values, std::vector<double>(bvh.motion.values.begin() + 8, bvh.motion.values.end()));
  const auto stepped = select_frames(bvh, 0, 1, 2, "small.bvh");
  EXPECT_EQ(stepped.motion.frame_count, 1);
  EXPECT_DOUBLE_EQ(stepped.motion.frame_time, 2 * 0.0333333);
  EXPECT_THAT([&] { select_frames(bvh, 0, 2, 1, "small.bvh"); },
              testing::ThrowsMessage<Error>(StartsWith("small.bvh: frame range 0..2 is empty or outside")));
  EXPECT_THROW(select_frames(bvh, 1, 0, 1, "small.bvh"), Error);
  EXPECT_THROW(select_frames(bvh, 0, 1, 0, "small.bvh"), Error);
}

// FK world positions of every joint and End Site of frame k.
std::vector<glm::dvec3> points(const BvhFile& bvh, int k, bool metric) {
  std::vector<glm::dmat4> world(bvh.skeleton.joints.size());
  if (metric) {
    forward_kinematics_metric(bvh.skeleton, bvh.motion.frame(k), world);
  } else {
    forward_kinematics(bvh.skeleton, bvh.motion.frame(k), world);
  }
  std::vector<glm::dvec3> out;
  for (std::size_t j = 0; j < world.size(); ++j) {
    out.emplace_back(world[j][3]);
    const auto& site = bvh.skeleton.joints[j].end_site;
    if (site) {
      const glm::dvec3 local = metric ? bvh.skeleton.units.scale * (bvh.skeleton.units.rotation * *site) : *site;
      out.emplace_back(world[j] * glm::dvec4(local, 1.0));
    }
  }
  return out;
}

TEST(ChangeAxes, PermutesThePoseExactlyAndKeepsTheMetricMotion) {
  const auto bvh = parse_bvh(kSmall, "small.bvh");
  for (int axis = 0; axis < 3; ++axis)
    for (bool negative : {false, true}) {
      SCOPED_TRACE(testing::Message() << "axis " << axis << (negative ? " negative" : ""));
      auto moved = bvh;
      const glm::dmat3 q = glm::transpose(up_axis_rotation(axis, negative));  // file Y-up → this axis up
      change_axes(moved, q);
      EXPECT_EQ(up_axis_name(moved.skeleton.units), std::string(negative ? "-" : "") + "xyz"[axis]);
      for (int k = 0; k < 2; ++k) {
        const auto a = points(bvh, k, false), b = points(moved, k, false);
        const auto am = points(bvh, k, true), bm = points(moved, k, true);
        ASSERT_EQ(a.size(), b.size());
        for (std::size_t i = 0; i < a.size(); ++i)
          for (int c = 0; c < 3; ++c) {
            EXPECT_NEAR(b[i][c], (q * a[i])[c], 1e-12);
            EXPECT_NEAR(bm[i][c], am[i][c], 1e-12);
          }
      }
      // Re-detected from the rewritten file, the same up axis.
      TempDir dir;
      write_bvh(dir.path() / "m.bvh", moved);
      EXPECT_EQ(up_axis_name(read_bvh(dir.path() / "m.bvh").skeleton.units), up_axis_name(moved.skeleton.units));
    }
  auto copy = bvh;
  EXPECT_THROW(change_axes(copy, glm::dmat3(glm::dvec3(1, 0, 0), glm::dvec3(0, 0.6, 0.8), glm::dvec3(0, -0.8, 0.6))),
               std::invalid_argument);
  EXPECT_THROW(change_axes(copy, glm::dmat3(-1.0)), std::invalid_argument);  // a reflection
}

TEST(ScaleLengths, ScalesFileLengthsNotTheMetricMotion) {
  const auto bvh = parse_bvh(kSmall, "small.bvh");
  auto scaled = bvh;
  scale_lengths(scaled, 0.5);
  EXPECT_DOUBLE_EQ(scaled.skeleton.units.scale, 2 * bvh.skeleton.units.scale);
  const auto a = points(bvh, 1, false), b = points(scaled, 1, false);
  const auto am = points(bvh, 1, true), bm = points(scaled, 1, true);
  for (std::size_t i = 0; i < a.size(); ++i)
    for (int c = 0; c < 3; ++c) {
      EXPECT_NEAR(b[i][c], 0.5 * a[i][c], 1e-12);
      EXPECT_NEAR(bm[i][c], am[i][c], 1e-12);
    }
  EXPECT_THROW(scale_lengths(scaled, 0.0), std::invalid_argument);
}

}  // namespace
}  // namespace hypotrack
