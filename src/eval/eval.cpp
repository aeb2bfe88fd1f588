#include "hypotrack/eval/eval.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "hypotrack/io/trc.hpp"
#include "hypotrack/model/body_model.hpp"
#include "hypotrack/util/atomic_file.hpp"
#include "hypotrack/util/error.hpp"
#include "hypotrack/util/text_file.hpp"

namespace hypotrack {
namespace {

constexpr double kPckThresholdMm = 50.0;
constexpr std::size_t kPelvis = 0, kNeck = 13;   // in humaneva_marker_names() order
// Metres (or millimetres, which the unit check catches): far beyond any capture volume, and
// small enough that sums of squared errors stay finite.
constexpr double kMaxMarkerCoordinate = 1e6;

double median(std::vector<double> v) {
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

// Pelvis (0) to neck (13) per frame: the unit check's yardstick.
double median_trunk(const MarkerSequence& s) {
  std::vector<double> d;
  for (const auto& m : s.markers) d.push_back(glm::length(m[kNeck] - m[kPelvis]));
  return median(std::move(d));
}

}  // namespace

namespace {

// The 15 markers of one markers.jsonl / frames.jsonl line, after its frame number.
struct MarkerLine {
  int frame = 0;
  std::vector<glm::dvec3> markers;
};

MarkerLine parse_marker_line(const std::string& line, const std::filesystem::path& file, int number) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(line);
  } catch (const nlohmann::json::exception&) {
    fail_at(file, number, "not a JSON object");
  }
  if (!j.is_object() || !j.contains("frame") || !j["frame"].is_number_integer()) fail_at(file, number, "no integer \"frame\"");
  if (!j.contains("markers") || !j["markers"].is_object()) fail_at(file, number, "no \"markers\" object");
  MarkerLine out{j["frame"].get<int>(), {}};
  for (const auto name : humaneva_marker_names()) {
    const auto it = j["markers"].find(std::string(name));
    if (it == j["markers"].end()) fail_at(file, number, fmt::format("frame {} has no marker '{}'", out.frame, name));
    if (!it->is_array() || it->size() != 3 || !(*it)[0].is_number() || !(*it)[1].is_number() || !(*it)[2].is_number())
      fail_at(file, number, fmt::format("marker '{}' is not [x, y, z]", name));
    const glm::dvec3 m((*it)[0].get<double>(), (*it)[1].get<double>(), (*it)[2].get<double>());
    for (int a = 0; a < 3; ++a)
      if (!(std::abs(m[a]) <= kMaxMarkerCoordinate))
        fail_at(file, number, fmt::format("marker '{}' has a coordinate of {} (beyond ±{:g})", name, m[a], kMaxMarkerCoordinate));
    out.markers.push_back(m);
  }
  return out;
}

// The .jsonl file a markers argument names: itself, or a folder's markers.jsonl or frames.jsonl.
std::filesystem::path marker_records(const std::filesystem::path& file_or_dir) {
  if (!is_folder(file_or_dir)) return file_or_dir;
  for (const char* name : {"markers.jsonl", "frames.jsonl"})
    if (path_exists(file_or_dir / name)) return file_or_dir / name;
  throw Error(fmt::format("{}: has neither markers.jsonl nor frames.jsonl", file_or_dir.string()));
}

// A TRC's markers by HumanEva name, converted to metres.
MarkerSequence trc_marker_sequence(const std::filesystem::path& file) {
  const TrcData trc = read_trc(file);
  const auto names = humaneva_marker_names();
  std::vector<std::size_t> columns;
  std::string missing;
  for (const auto name : names) {
    const auto it = std::find(trc.markers.begin(), trc.markers.end(), name);
    if (it == trc.markers.end()) missing += (missing.empty() ? "" : ", ") + std::string(name);
    columns.push_back(static_cast<std::size_t>(it - trc.markers.begin()));
  }
  if (!missing.empty())
    throw Error(fmt::format("{}: has no marker {} (eval needs the 15 HumanEva markers by name)", file.string(), missing));
  MarkerSequence s;
  s.source = file.string();
  s.frames = trc.frames;
  const double scale = trc.metres_per_unit();
  for (std::size_t k = 0; k < trc.frames.size(); ++k) {
    std::vector<glm::dvec3> markers;
    for (std::size_t m = 0; m < names.size(); ++m) {
      const glm::dvec3 p = trc.positions[k][columns[m]];
      if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
        throw Error(fmt::format("{}: frame {} has no value for marker '{}'", file.string(), trc.frames[k], names[m]));
      markers.push_back(p * scale);
    }
    s.markers.push_back(std::move(markers));
  }
  return s;
}

}  // namespace

MarkerSequence read_marker_sequence(const std::filesystem::path& file_or_dir) {
  if (file_or_dir.extension() == ".trc") return trc_marker_sequence(file_or_dir);
  if (file_or_dir.extension() == ".bvh") return bvh_marker_sequence(read_bvh(file_or_dir), file_or_dir.string());
  const std::filesystem::path file = marker_records(file_or_dir);
  std::ifstream in = open_text_file(file, text_kind::kRecords);
  MarkerSequence s;
  s.source = file.string();
  std::string line;
  int number = 0;
  while (read_record_line(in, line, file, number + 1, text_kind::kRecords)) {
    ++number;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    MarkerLine m = parse_marker_line(line, file, number);
    if (!s.frames.empty() && m.frame <= s.frames.back())
      fail_at(file, number, fmt::format("frame {} does not follow frame {}", m.frame, s.frames.back()));
    s.frames.push_back(m.frame);
    s.markers.push_back(std::move(m.markers));
  }
  if (s.frames.empty()) throw Error(fmt::format("{}: no frames", file.string()));
  return s;
}

void write_markers_trc(const std::filesystem::path& records, const std::filesystem::path& trc, double rate, double video_fps) {
  const auto names = humaneva_marker_names();
  const std::vector<std::string> markers(names.begin(), names.end());
  // Two passes, a line at a time: the header needs the frame count and the first frame.
  int count = 0, first = 0;
  {
    std::ifstream in = open_text_file(records, text_kind::kRecords);
    for (std::string line; read_record_line(in, line, records, count + 1, text_kind::kRecords); ++count)
      if (count == 0) first = parse_marker_line(line, records, 1).frame;
  }
  write_file_atomic(trc, [&](std::ostream& out) {
    write_trc_header(out, trc, markers, rate, count, first);
    std::ifstream in = open_text_file(records, text_kind::kRecords);
    int number = 0;
    for (std::string line; read_record_line(in, line, records, number + 1, text_kind::kRecords);) {
      const MarkerLine m = parse_marker_line(line, records, ++number);
      write_trc_row(out, m.frame, m.frame / video_fps, m.markers);
    }
  });
}

MarkerSequence bvh_marker_sequence(const BvhFile& bvh, const std::string& source) {
  const BodyModel body = build_body_model(bvh.skeleton);
  MarkerSequence s;
  s.source = source;
  for (int k = 0; k < bvh.motion.frame_count; ++k) {
    s.frames.push_back(k);
    s.markers.push_back(humaneva_markers(bvh.skeleton, body, bvh.motion.frame(k)));
  }
  if (s.frames.empty()) throw Error(fmt::format("{}: no frames", source));
  return s;
}

void check_same_skeleton(const BvhFile& truth, const BvhFile& estimate, const std::string& truth_name,
                         const std::string& estimate_name) {
  const auto& a = truth.skeleton.joints;
  const auto& b = estimate.skeleton.joints;
  if (a.size() != b.size())
    throw Error(fmt::format("{}: skeleton mismatch: {} joints against {} in {}", estimate_name, b.size(), a.size(), truth_name));
  for (std::size_t j = 0; j < a.size(); ++j)
    if (a[j].name != b[j].name || a[j].parent != b[j].parent)
      throw Error(fmt::format("{}: skeleton mismatch at joint {} ('{}' against '{}' in {})", estimate_name, j, b[j].name,
                              a[j].name, truth_name));
  const double ra = truth.skeleton.units.scale, rb = estimate.skeleton.units.scale;
  if (std::abs(ra - rb) > 1e-6 * std::max(ra, rb))
    throw Error(fmt::format("{}: unit mismatch: {} m per file unit against {} in {}", estimate_name, rb, ra, truth_name));
}

std::vector<glm::dvec3> procrustes_align(const std::vector<glm::dvec3>& from, const std::vector<glm::dvec3>& to) {
  const std::size_t n = from.size();
  glm::dvec3 mf(0.0), mt(0.0);
  for (std::size_t i = 0; i < n; ++i) mf += from[i], mt += to[i];
  mf /= static_cast<double>(n);
  mt /= static_cast<double>(n);
  cv::Matx33d h = cv::Matx33d::zeros();
  double var = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const glm::dvec3 a = from[i] - mf, b = to[i] - mt;
    var += glm::dot(a, a);
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) h(r, c) += b[r] * a[c];   // Σ to · fromᵀ
  }
  cv::Matx33d u, vt;
  cv::Matx31d w;
  cv::SVD::compute(h, w, u, vt);
  cv::Matx33d d = cv::Matx33d::eye();
  if (cv::determinant(u * vt) < 0) d(2, 2) = -1;   // a rotation, not a reflection
  const cv::Matx33d r = u * d * vt;
  const double scale = var > 0 ? (w(0) * d(0, 0) + w(1) * d(1, 1) + w(2) * d(2, 2)) / var : 1.0;
  std::vector<glm::dvec3> out(n);
  for (std::size_t i = 0; i < n; ++i) {
    const glm::dvec3 a = from[i] - mf;
    const cv::Vec3d q = r * cv::Vec3d(a.x, a.y, a.z);
    out[i] = mt + scale * glm::dvec3(q[0], q[1], q[2]);
  }
  return out;
}

EvalResult evaluate(const MarkerSequence& truth, const MarkerSequence& estimate) {
  for (int f : truth.frames)
    if (!std::binary_search(estimate.frames.begin(), estimate.frames.end(), f))
      throw Error(fmt::format("{}: missing frame {} (the truth {} has it)", estimate.source, f, truth.source));
  for (int f : estimate.frames)
    if (!std::binary_search(truth.frames.begin(), truth.frames.end(), f))
      throw Error(fmt::format("{}: frame {} is not in the truth {}", estimate.source, f, truth.source));
  const double ta = median_trunk(truth), tb = median_trunk(estimate);
  if (!(tb > 0.5 * ta && tb < 2.0 * ta))
    throw Error(fmt::format("{}: unit mismatch: pelvis-to-neck is {:.4g} against {:.4g} in {} (both must be metres)",
                            estimate.source, tb, ta, truth.source));

  EvalResult r;
  r.frames = truth.frames;
  const std::size_t markers = truth.markers.front().size();
  r.per_joint_mm.assign(markers, 0.0);
  std::size_t below = 0;
  for (std::size_t k = 0; k < truth.frames.size(); ++k) {
    const auto& t = truth.markers[k];
    const auto& e = estimate.markers[k];   // same frame numbers, same order
    const auto aligned = procrustes_align(e, t);
    const glm::dvec3 root_shift = t[kPelvis] - e[kPelvis];
    std::vector<double> err(markers);
    double sum = 0, sum_pa = 0, sum_root = 0;
    for (std::size_t m = 0; m < markers; ++m) {
      err[m] = 1000.0 * glm::length(e[m] - t[m]);
      sum += err[m];
      sum_pa += 1000.0 * glm::length(aligned[m] - t[m]);
      sum_root += 1000.0 * glm::length(e[m] + root_shift - t[m]);
      r.per_joint_mm[m] += err[m];
      if (err[m] < kPckThresholdMm) ++below;
    }
    r.per_frame_mm.push_back(sum / static_cast<double>(markers));
    r.per_frame_pa_mm.push_back(sum_pa / static_cast<double>(markers));
    r.per_frame_root_aligned_mm.push_back(sum_root / static_cast<double>(markers));
    r.errors_mm.push_back(std::move(err));
  }
  const double n = static_cast<double>(truth.frames.size());
  for (auto& j : r.per_joint_mm) j /= n;
  for (std::size_t k = 0; k < r.per_frame_mm.size(); ++k) {
    r.mpjpe_mm += r.per_frame_mm[k] / n;
    r.pa_mpjpe_mm += r.per_frame_pa_mm[k] / n;
    r.root_aligned_mpjpe_mm += r.per_frame_root_aligned_mm[k] / n;
  }
  r.pck_50mm = static_cast<double>(below) / (n * static_cast<double>(markers));
  return r;
}

RaySplit pelvis_ray_split(const MarkerSequence& truth, const MarkerSequence& estimate, const glm::dvec3& camera_centre) {
  RaySplit s;
  for (std::size_t k = 0; k < truth.frames.size(); ++k) {
    const glm::dvec3 t = truth.markers[k][kPelvis], e = estimate.markers[k][kPelvis];
    const glm::dvec3 ray = glm::normalize(t - camera_centre);
    const glm::dvec3 d = e - t;
    const double along = glm::dot(d, ray);
    s.along_mm.push_back(1000.0 * along);
    s.across_mm.push_back(1000.0 * glm::length(d - along * ray));
  }
  const double n = static_cast<double>(s.along_mm.size());
  for (std::size_t k = 0; k < s.along_mm.size(); ++k) {
    s.mean_along_mm += s.along_mm[k] / n;
    s.mean_abs_along_mm += std::abs(s.along_mm[k]) / n;
    s.mean_across_mm += s.across_mm[k] / n;
  }
  return s;
}

}  // namespace hypotrack
