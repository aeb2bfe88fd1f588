// TRC marker files: a real Pose2Sim TRC, the round trip (an empty cell included), eval reading a
// TRC in metres and in millimetres made from a BVH (0 mm against the BVH), track's markers.trc
// from frames.jsonl, and the bad files, each a one-line Error naming the file and line.
#include "hypotrack/io/trc.hpp"

#include <gtest/gtest.h>

#include "error_of.hpp"
#include <unistd.h>

#include <cmath>
#include <fstream>
#include <functional>
#include <sstream>
#include <limits>
#include <nlohmann/json.hpp>

#include "hypotrack/eval/eval.hpp"
#include "hypotrack/io/bvh.hpp"
#include "hypotrack/model/body_model.hpp"
#include "hypotrack/util/error.hpp"

namespace hypotrack {
namespace {

namespace fs = std::filesystem;
const fs::path kData = HYPOTRACK_DATA_DIR;

fs::path fresh_dir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("hypotrack_trc_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

MarkerSequence walk_markers() {
  BvhFile bvh = read_bvh(kData / "mocap" / "cmu_131_01_start_walk_stop.bvh");
  bvh = select_frames(bvh, 100, 130, 3, "test");
  return bvh_marker_sequence(bvh, "walk");
}

TrcData as_trc(const MarkerSequence& s, double scale) {
  TrcData t;
  const auto names = humaneva_marker_names();
  t.markers.assign(names.begin(), names.end());
  t.rate = 40;
  t.frames = s.frames;
  for (std::size_t k = 0; k < s.frames.size(); ++k) {
    t.times.push_back(s.frames[k] / 40.0);
    std::vector<glm::dvec3> row;
    for (const auto& m : s.markers[k]) row.push_back(m * scale);
    t.positions.push_back(row);
  }
  return t;
}

TEST(Trc, ReadsPose2SimsRealFile) {
  const TrcData t = read_trc(kData / "keypoints" / "pose2sim_static_0-12.trc");
  EXPECT_EQ(t.rate, 60.0);
  EXPECT_EQ(t.units, "m");
  ASSERT_EQ(t.markers.size(), 21u);
  EXPECT_EQ(t.markers.front(), "RHip");
  EXPECT_EQ(t.markers.back(), "LWrist");
  ASSERT_EQ(t.frames.size(), 12u);
  EXPECT_EQ(t.frames.front(), 1);
  EXPECT_DOUBLE_EQ(t.times.front(), 0.016666666666666666);
  EXPECT_DOUBLE_EQ(t.positions[0][0].x, -0.0805892909022766);
  EXPECT_DOUBLE_EQ(t.positions[0][0].y, 0.8696950332650176);
  // Its markers are Pose2Sim's, not the HumanEva ones eval compares.
  EXPECT_EQ(error_of([&] { read_marker_sequence(kData / "keypoints" / "pose2sim_static_0-12.trc"); }),
            (kData / "keypoints" / "pose2sim_static_0-12.trc").string() +
                ": has no marker pelvis, left_hip, right_hip, left_knee, right_knee, left_ankle, right_ankle, left_shoulder, "
                "right_shoulder, left_elbow, right_elbow, left_wrist, right_wrist, neck, head_top (eval needs the 15 HumanEva "
                "markers by name)");
}

TEST(Trc, RoundTripsWithAnEmptyCell) {
  const fs::path dir = fresh_dir("round");
  TrcData t = as_trc(walk_markers(), 1.0);
  t.positions[2][4].y = std::numeric_limits<double>::quiet_NaN();
  write_trc(dir / "a.trc", t);
  const TrcData r = read_trc(dir / "a.trc");
  EXPECT_EQ(r.markers, t.markers);
  EXPECT_EQ(r.frames, t.frames);
  EXPECT_EQ(r.times, t.times);
  EXPECT_EQ(r.rate, 40.0);
  for (std::size_t k = 0; k < t.frames.size(); ++k)
    for (std::size_t m = 0; m < t.markers.size(); ++m)
      for (int a = 0; a < 3; ++a)
        if (k == 2 && m == 4 && a == 1)
          EXPECT_TRUE(std::isnan(r.positions[k][m][a]));
        else
          EXPECT_EQ(r.positions[k][m][a], t.positions[k][m][a]);
  // Pose2Sim's header exactly.
  std::ifstream in(dir / "a.trc");
  std::string l1, l2, l3, l4;
  std::getline(in, l1), std::getline(in, l2), std::getline(in, l3), std::getline(in, l4);
  EXPECT_EQ(l1, "PathFileType\t4\t(X/Y/Z)\ta.trc");
  EXPECT_EQ(l2, "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames");
  EXPECT_EQ(l3, "40\t40\t11\t15\tm\t40\t0\t11");
  EXPECT_EQ(l4.substr(0, 25), "Frame#\tTime\tpelvis\t\t\tleft");
  // eval: the needed marker is empty in frame 2.
  EXPECT_EQ(error_of([&] { read_marker_sequence(dir / "a.trc"); }), (dir / "a.trc").string() + ": frame 2 has no value for marker 'right_knee'");
}

// A TRC made from a BVH is that BVH's motion to eval, in metres or in millimetres.
TEST(Trc, EvalOfATrcAgainstItsBvhIsZero) {
  const fs::path dir = fresh_dir("eval");
  const MarkerSequence truth = walk_markers();
  write_trc(dir / "m.trc", as_trc(truth, 1.0));
  TrcData mm = as_trc(truth, 1000.0);
  mm.units = "mm";
  // write_trc writes metres; a millimetre file as another tool writes it.
  std::ostringstream text;
  write_trc_header(text, "mm.trc", mm.markers, mm.rate, static_cast<int>(mm.frames.size()), 0);
  for (std::size_t k = 0; k < mm.frames.size(); ++k) write_trc_row(text, mm.frames[k], mm.times[k], mm.positions[k]);
  std::string s = text.str();
  s.replace(s.find("\tm\t"), 3, "\tmm\t");
  std::ofstream(dir / "mm.trc") << s;
  for (const char* name : {"m.trc", "mm.trc"}) {
    const MarkerSequence e = read_marker_sequence(dir / name);
    const EvalResult r = evaluate(truth, e);
    EXPECT_EQ(r.frames, truth.frames) << name;
    EXPECT_LT(r.mpjpe_mm, 1e-6) << name;
  }
  EXPECT_EQ(error_of([] { write_trc("x.trc", TrcData{{}, 1, "mm", {}, {}, {}}); }), "x.trc: TRC written in metres, not mm");
}

// track's markers.trc: frames.jsonl's markers, Frame# the video frame, Time frame / fps.
TEST(Trc, MarkersTrcFromFramesJsonl) {
  const fs::path dir = fresh_dir("jsonl");
  const MarkerSequence truth = walk_markers();
  {
    std::ofstream out(dir / "frames.jsonl");
    const auto names = humaneva_marker_names();
    for (std::size_t k = 0; k < truth.frames.size(); ++k) {
      nlohmann::json markers;
      for (std::size_t m = 0; m < names.size(); ++m)
        markers[std::string(names[m])] = {truth.markers[k][m].x, truth.markers[k][m].y, truth.markers[k][m].z};
      out << nlohmann::json{{"frame", 2 * truth.frames[k] + 4}, {"markers", markers}}.dump() << "\n";
    }
  }
  write_markers_trc(dir / "frames.jsonl", dir / "markers.trc", 15.0, 30.0);
  const TrcData t = read_trc(dir / "markers.trc");
  EXPECT_EQ(t.rate, 15.0);
  ASSERT_EQ(t.frames.size(), truth.frames.size());
  EXPECT_EQ(t.frames[1], 2 * truth.frames[1] + 4);
  EXPECT_DOUBLE_EQ(t.times[1], (2 * truth.frames[1] + 4) / 30.0);
  const MarkerSequence a = read_marker_sequence(dir / "markers.trc"), b = read_marker_sequence(dir / "frames.jsonl");
  EXPECT_EQ(a.frames, b.frames);
  EXPECT_EQ(a.markers, b.markers);
}

TEST(Trc, BadFilesAreOneLineErrorsNamingTheLine) {
  const std::string good = "PathFileType\t4\t(X/Y/Z)\ta.trc\n"
                           "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames\n"
                           "30\t30\t2\t2\tm\t30\t0\t2\n"
                           "Frame#\tTime\tA\t\t\tB\t\t\n"
                           "\t\tX1\tY1\tZ1\tX2\tY2\tZ2\n"
                           "0\t0\t1\t2\t3\t4\t5\t6\n"
                           "1\t0.033\t1\t2\t3\t4\t5\t6\n";
  EXPECT_EQ(parse_trc(good, "a.trc").positions[1][1], glm::dvec3(4, 5, 6));
  // Windows line ends and a trailing tab are the same file.
  std::string crlf;
  for (char c : good) crlf += c == '\n' ? std::string("\t\r\n") : std::string(1, c);
  EXPECT_EQ(parse_trc(crlf, "a.trc").positions[1][1], glm::dvec3(4, 5, 6));
  const auto bad = [&](const std::string& from, const std::string& to) {
    std::string s = good;
    s.replace(s.find(from), from.size(), to);
    return error_of([&] { parse_trc(s, "a.trc"); });
  };
  EXPECT_EQ(error_of([] { parse_trc("hello\n", "a.trc"); }), "a.trc:1: does not start with PathFileType (not a TRC file)");
  EXPECT_EQ(error_of([] { parse_trc("PathFileType\t4\n", "a.trc"); }), "a.trc:1: ends before the DataRate ... keys header line (not a TRC file)");
  EXPECT_EQ(bad("\tm\t", "\tinch\t"), "a.trc:3: Units 'inch' is not m, cm or mm");
  EXPECT_EQ(bad("30\t30\t2\t2", "0\t30\t2\t2"), "a.trc:3: DataRate '0' is not a positive number");
  EXPECT_EQ(bad("30\t30\t2\t2", "30\t30\t2\t3"), "a.trc:4: 2 marker names, NumMarkers says 3");
  EXPECT_EQ(bad("30\t30\t2\t2", "30\t30\t3\t2"), "a.trc:7: 2 rows, NumFrames says 3");
  EXPECT_EQ(bad("30\t30\t2\t2", "30\t30\t1\t2"), "a.trc:7: more rows than NumFrames says (1)");
  // The header bounds the rows' cells before any is read: short rows of many markers cost them all.
  EXPECT_EQ(bad("30\t30\t2\t2", "30\t30\t2\t100000"), "a.trc:3: NumMarkers 100000: more than the limit of 1000 (docs/limits.md)");
  EXPECT_EQ(bad("30\t30\t2\t2", "30\t30\t2000000\t2"), "a.trc:3: NumFrames 2000000: more than the limit of 1000000 (docs/limits.md)");
  EXPECT_EQ(bad("0.033\t1\t2\t3\t4", "0.033\t1\t2\tx\t4"), "a.trc:7: frame 1: marker 'A' Z is 'x', not a number within ±1e+07");
  EXPECT_EQ(bad("0.033\t1\t2\t3\t4\t5\t6", "0.033\t1\t2\t3\t4\t5\t6\t7"), "a.trc:7: 9 values, 2 markers take 8");
  EXPECT_EQ(bad("1\t0.033", "0\t0.033"), "a.trc:7: frame 0 does not follow frame 0");
  EXPECT_EQ(bad("1\t0.033", "one\t0.033"), "a.trc:7: Frame# 'one' is not a whole number");
}

}  // namespace
}  // namespace hypotrack
