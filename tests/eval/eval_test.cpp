// Accuracy metrics against known answers: zero against itself, a known offset, a known rigid
// motion removed by Procrustes, and the one-line errors for missing frames and wrong units.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <glm/gtc/matrix_transform.hpp>

#include "hypotrack/eval/eval.hpp"
#include "hypotrack/io/bvh.hpp"
#include "hypotrack/model/body_model.hpp"
#include "hypotrack/util/error.hpp"

namespace hypotrack {
namespace {

const std::filesystem::path kData = HYPOTRACK_DATA_DIR;

MarkerSequence truth_sequence() {
  BvhFile bvh = read_bvh(kData / "mocap" / "cmu_01_01_forward_jumps.bvh");
  bvh = select_frames(bvh, 0, 200, 10, "test");
  return bvh_marker_sequence(bvh, "truth");
}

TEST(Eval, TruthAgainstItselfIsZero) {
  const MarkerSequence t = truth_sequence();
  const EvalResult r = evaluate(t, t);
  EXPECT_EQ(r.frames.size(), t.frames.size());
  EXPECT_EQ(r.mpjpe_mm, 0.0);
  EXPECT_NEAR(r.pa_mpjpe_mm, 0.0, 1e-6);
  EXPECT_EQ(r.pck_50mm, 1.0);
  for (double j : r.per_joint_mm) EXPECT_EQ(j, 0.0);
}

TEST(Eval, ConstantOffsetGivesThatError) {
  const MarkerSequence t = truth_sequence();
  MarkerSequence e = t;
  for (auto& frame : e.markers)
    for (auto& m : frame) m += glm::dvec3(0.03, 0.0, 0.04);   // 50 mm
  const EvalResult r = evaluate(t, e);
  EXPECT_NEAR(r.mpjpe_mm, 50.0, 1e-9);
  EXPECT_NEAR(r.pa_mpjpe_mm, 0.0, 1e-6);   // a translation is aligned away
  EXPECT_NEAR(r.root_aligned_mpjpe_mm, 0.0, 1e-9);   // and so by moving the pelvis onto the truth's
  for (double f : r.per_frame_mm) EXPECT_NEAR(f, 50.0, 1e-9);
  for (double j : r.per_joint_mm) EXPECT_NEAR(j, 50.0, 1e-9);

  for (auto& frame : e.markers)
    for (auto& m : frame) m -= glm::dvec3(0.0, 0.0, 0.04 + 0.01);   // now 30 mm sideways, 10 mm back: ≈ 31.6 mm
  EXPECT_EQ(evaluate(t, e).pck_50mm, 1.0);
}

// Root alignment takes out the pelvis's error only: a pose error relative to the pelvis stays.
TEST(Eval, RootAlignmentKeepsThePoseError) {
  const MarkerSequence t = truth_sequence();
  MarkerSequence e = t;
  for (auto& frame : e.markers) {
    for (auto& m : frame) m += glm::dvec3(0.2, 0.0, 0.0);
    frame[11] += glm::dvec3(0.0, 0.15, 0.0);   // the left wrist 150 mm up besides
  }
  const EvalResult r = evaluate(t, e);
  EXPECT_NEAR(r.root_aligned_mpjpe_mm, 150.0 / 15.0, 1e-9);
  for (double f : r.per_frame_root_aligned_mm) EXPECT_NEAR(f, 10.0, 1e-9);
  EXPECT_GT(r.mpjpe_mm, 200.0);
}

// The pelvis error split along a camera's line of sight and across it, signed along it.
TEST(Eval, PelvisRaySplitOnAKnownGeometry) {
  MarkerSequence t, e;
  t.frames = e.frames = {0, 1};
  t.markers.assign(2, std::vector<glm::dvec3>(15, glm::dvec3(0.0, 1.0, 4.0)));
  e.markers = t.markers;
  e.markers[0][0] += glm::dvec3(0.03, 0.0, 0.04);    // 40 mm farther from a camera at the origin, 30 mm across
  e.markers[1][0] += glm::dvec3(0.0, 0.0, -0.02);    // 20 mm nearer
  const glm::dvec3 camera(0.0, 1.0, 0.0);
  const RaySplit s = pelvis_ray_split(t, e, camera);
  ASSERT_EQ(s.along_mm.size(), 2u);
  EXPECT_NEAR(s.along_mm[0], 40.0, 1e-9);
  EXPECT_NEAR(s.across_mm[0], 30.0, 1e-9);
  EXPECT_NEAR(s.along_mm[1], -20.0, 1e-9);
  EXPECT_NEAR(s.across_mm[1], 0.0, 1e-9);
  EXPECT_NEAR(s.mean_along_mm, 10.0, 1e-9);
  EXPECT_NEAR(s.mean_abs_along_mm, 30.0, 1e-9);
  EXPECT_NEAR(s.mean_across_mm, 15.0, 1e-9);
}

TEST(Eval, ProcrustesRemovesAKnownSimilarityTransform) {
  const MarkerSequence t = truth_sequence();
  MarkerSequence e = t;
  const glm::dmat3 r(glm::rotate(glm::dmat4(1.0), 0.7, glm::normalize(glm::dvec3(0.3, 1.0, -0.2))));
  for (auto& frame : e.markers)
    for (auto& m : frame) m = 1.05 * (r * m) + glm::dvec3(0.2, -0.1, 0.5);
  const EvalResult res = evaluate(t, e);
  EXPECT_GT(res.mpjpe_mm, 100.0);
  EXPECT_NEAR(res.pa_mpjpe_mm, 0.0, 1e-6);

  // Noise on one marker is not aligned away.
  e.markers[0][3] += glm::dvec3(0.1, 0.0, 0.0);
  EXPECT_GT(evaluate(t, e).per_frame_pa_mm[0], 1.0);
}

TEST(Eval, MissingFramesAndUnitsAreErrors) {
  const MarkerSequence t = truth_sequence();
  MarkerSequence e = t;
  e.frames.pop_back();
  e.markers.pop_back();
  EXPECT_THROW(evaluate(t, e), Error);
  EXPECT_THROW(evaluate(e, t), Error);
  MarkerSequence mm = t;
  for (auto& frame : mm.markers)
    for (auto& m : frame) m *= 1000.0;
  try {
    evaluate(t, mm);
    FAIL() << "no unit error";
  } catch (const Error& err) {
    EXPECT_NE(std::string(err.what()).find("unit"), std::string::npos) << err.what();
  }
}

TEST(Eval, ReadsMarkerLinesAndRejectsIncompleteOnes) {
  const auto dir = std::filesystem::temp_directory_path() / ("hypotrack_eval_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const MarkerSequence t = truth_sequence();
  {
    std::ofstream out(dir / "frames.jsonl");
    out << "{\"frame\": 4, \"markers\": {\"pelvis\": [0, 1, 0]}}\n";
  }
  EXPECT_THROW(read_marker_sequence(dir), Error);   // 14 markers missing
  std::filesystem::remove_all(dir);
}

// A coordinate far outside any capture volume made MPJPE inf and PA-MPJPE NaN, printed with
// exit 0; such a line is refused.
TEST(Eval, MarkersFarOutOfRangeAreRefused) {
  const auto dir = std::filesystem::temp_directory_path() / ("hypotrack_eval_range_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const auto names = humaneva_marker_names();
  const auto write = [&](const std::string& pelvis) {
    std::ofstream out(dir / "markers.jsonl");
    out << "{\"frame\": 0, \"markers\": {";
    for (std::size_t m = 0; m < names.size(); ++m)
      out << (m ? ", " : "") << '"' << names[m] << "\": " << (m == 0 ? pelvis : "[0, 1, 0]");
    out << "}}\n";
  };
  write("[0.5, 1, 0]");
  EXPECT_EQ(read_marker_sequence(dir).markers.front().front(), glm::dvec3(0.5, 1.0, 0.0));
  write("[1e200, 1, 0]");
  try {
    read_marker_sequence(dir);
    ADD_FAILURE() << "accepted a marker at 1e200";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), (dir / "markers.jsonl").string() + ":1: marker 'pelvis' has a coordinate of 1e+200 (beyond ±1e+06)");
  }
  std::filesystem::remove_all(dir);
}

TEST(Eval, BvhSkeletonMismatchIsAnError) {
  const BvhFile a = read_bvh(kData / "mocap" / "cmu_01_01_forward_jumps.bvh");
  const BvhFile b = read_bvh(kData / "mocap" / "cmu_131_01_start_walk_stop.bvh");
  EXPECT_THROW(check_same_skeleton(a, b, "a", "b"), Error);
  BvhFile c = a;
  scale_lengths(c, 10.0);
  EXPECT_THROW(check_same_skeleton(a, c, "a", "c"), Error);
  EXPECT_NO_THROW(check_same_skeleton(a, a, "a", "a"));
}

}  // namespace
}  // namespace hypotrack
