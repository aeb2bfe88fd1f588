#include "hypotrack/init/initialise.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fmt/format.h>
#include <limits>
#include <map>
#include <numeric>
#include <optional>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include "hypotrack/keypoints/model_keypoints.hpp"
#include "hypotrack/track/marker_fit.hpp"
#include "hypotrack/util/error.hpp"
#include "init_template.h"

namespace hypotrack {
namespace {

using Clock = std::chrono::steady_clock;

// A keypoint's undistorted normalised image coordinates (x/z, y/z in the camera's frame).
glm::dvec2 normalised(const Camera& camera, const Keypoint2D& k) {
  const cv::Matx33d K(camera.fx, 0.0, camera.cx, 0.0, camera.fy, camera.cy, 0.0, 0.0, 1.0);
  const cv::Mat distortion(1, 5, CV_64F, const_cast<double*>(camera.distortion.data()));
  std::vector<cv::Point2d> in{{k.x + 0.5, k.y + 0.5}}, out;   // keypoints put pixel centres at integers
  cv::undistortPoints(in, out, K, distortion);
  return {out[0].x, out[0].y};
}

// Confidence-weighted linear triangulation (DLT) of one point from (camera, normalised point).
glm::dvec3 dlt(std::span<const Camera> cameras, std::span<const glm::dvec2> points, std::span<const double> weights,
               std::span<const int> views) {
  cv::Mat a(2 * static_cast<int>(views.size()), 4, CV_64F);
  for (std::size_t i = 0; i < views.size(); ++i) {
    const auto v = static_cast<std::size_t>(views[i]);
    const Camera& c = cameras[v];
    const auto row = [&](int r) { return cv::Vec4d(c.R[0][r], c.R[1][r], c.R[2][r], c.t[r]); };
    const cv::Vec4d ex = weights[v] * (points[v].x * row(2) - row(0)), ey = weights[v] * (points[v].y * row(2) - row(1));
    for (int k = 0; k < 4; ++k) {
      a.at<double>(static_cast<int>(2 * i), k) = ex[k];
      a.at<double>(static_cast<int>(2 * i + 1), k) = ey[k];
    }
  }
  cv::Mat w, u, vt;
  cv::SVD::compute(a, w, u, vt, cv::SVD::FULL_UV);
  const double h = vt.at<double>(3, 3);
  if (std::abs(h) < 1e-12) return glm::dvec3(std::numeric_limits<double>::quiet_NaN());
  return {vt.at<double>(3, 0) / h, vt.at<double>(3, 1) / h, vt.at<double>(3, 2) / h};
}

// The person's height in each view's image (pixels): the extent of the confident keypoints
// from the top of the head (above the eyes) to the ankles, about 0.9 of it.
double person_pixels(const KeypointSet& k, float min_confidence) {
  float top = std::numeric_limits<float>::max(), bottom = std::numeric_limits<float>::lowest();
  for (const Keypoint2D& p : k)
    if (p.confidence >= min_confidence) {
      top = std::min(top, p.y);
      bottom = std::max(bottom, p.y);
    }
  return bottom > top ? (bottom - top) / 0.9 : 0.0;
}

glm::dvec2 pixel(const Keypoint2D& k) { return {k.x + 0.5, k.y + 0.5}; }

// COCO-17 pairs whose distance is a segment's length: both sides of each limb, the hips' and the
// shoulders' widths, and the torso (the hips' midpoint to the shoulders').
struct Segment {
  const char* name;
  int a0, b0, a1, b1;   // the two sides' keypoints (a1 < 0: one segment)
};
constexpr std::array<Segment, 7> kSegments = {{{"upper_arm", 5, 7, 6, 8},
                                                {"forearm", 7, 9, 8, 10},
                                                {"thigh", 11, 13, 12, 14},
                                                {"shank", 13, 15, 14, 16},
                                                {"hips", 11, 12, -1, -1},
                                                {"shoulders", 5, 6, -1, -1},
                                                {"torso", -2, -2, -1, -1}}};

// A segment's length on each side (left, right; one value for the widths and the torso), where
// both its points are.
template <class Valid>
std::array<std::optional<double>, 2> side_lengths(const Segment& s, std::span<const glm::dvec3> p, Valid valid) {
  if (s.a0 == -2) {
    if (!valid(5) || !valid(6) || !valid(11) || !valid(12)) return {};
    return {glm::length(0.5 * (p[5] + p[6]) - 0.5 * (p[11] + p[12])), std::nullopt};
  }
  std::array<std::optional<double>, 2> out;
  const std::array<std::pair<int, int>, 2> sides{{{s.a0, s.b0}, {s.a1, s.b1}}};
  for (std::size_t i = 0; i < 2; ++i) {
    const auto [a, b] = sides[i];
    if (a >= 0 && valid(a) && valid(b)) out[i] = glm::length(p[static_cast<std::size_t>(a)] - p[static_cast<std::size_t>(b)]);
  }
  return out;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

bool is_ancestor_or_self(const Skeleton& s, int ancestor, int joint) {
  for (int j = joint; j >= 0; j = s.joints[static_cast<std::size_t>(j)].parent)
    if (j == ancestor) return true;
  return false;
}

// Scales the template's bones: each limb bone by its segment's factor, the joints between the
// pelvis and the thighs by the hips', between the torso and the upper arms by the shoulders',
// the spine and neck by the torso's, everything else (feet, hands, the head) by `overall`.
void scale_template(BvhFile& bvh, const BodyModel& body, const std::map<std::string, double>& factor, double overall) {
  Skeleton& s = bvh.skeleton;
  const auto bone = [&](const char* part) { return body.parts[static_cast<std::size_t>(body.find(part))].bone; };
  const auto f = [&](const char* segment) { return factor.at(segment); };
  const std::vector<std::pair<int, const char*>> limbs = {
      {bone("left_upper_leg"), "thigh"},    {bone("right_upper_leg"), "thigh"},    {bone("left_lower_leg"), "shank"},
      {bone("right_lower_leg"), "shank"},   {bone("left_upper_arm"), "upper_arm"}, {bone("right_upper_arm"), "upper_arm"},
      {bone("left_lower_arm"), "forearm"},  {bone("right_lower_arm"), "forearm"}};
  const int head = bone("head");
  const std::array<int, 2> thighs{bone("left_upper_leg"), bone("right_upper_leg")};
  const std::array<int, 2> arms{bone("left_upper_arm"), bone("right_upper_arm")};
  for (std::size_t j = 1; j < s.joints.size(); ++j) {
    Joint& joint = s.joints[j];
    const int self = static_cast<int>(j);
    double k = overall;
    if (const auto l = std::find_if(limbs.begin(), limbs.end(), [&](const auto& e) { return e.first == joint.parent; });
        l != limbs.end())
      k = f(l->second);
    else if (is_ancestor_or_self(s, self, thighs[0]) || is_ancestor_or_self(s, self, thighs[1]))
      k = is_ancestor_or_self(s, self, head) ? f("torso") : f("hips");
    else if (is_ancestor_or_self(s, self, arms[0]) || is_ancestor_or_self(s, self, arms[1]))
      k = is_ancestor_or_self(s, self, head) ? f("torso") : f("shoulders");
    else if (is_ancestor_or_self(s, self, head))
      k = f("torso");
    joint.offset *= k;
    if (joint.end_site) *joint.end_site *= overall;
  }
  s.joints[0].offset *= overall;
  // The root's position channels hold its place: scaled with the figure.
  for (int c = 0; c < static_cast<int>(s.joints[0].channels.size()); ++c)
    if (!is_rotation(s.joints[0].channels[static_cast<std::size_t>(c)]))
      bvh.motion.values[static_cast<std::size_t>(s.joints[0].first_channel + c)] *= overall;
}

// Roberts' first six DOFs: the root's translation and the torso's orientation (docs/body_model.md).
constexpr std::array<int, 6> kRootDofs{0, 1, 2, 3, 4, 5};
constexpr std::array<int, 3> kTranslationDofs{0, 1, 2};
// The torso's keypoints: shoulders and hips.
constexpr std::array<int, 4> kTorsoKeypoints{5, 6, 11, 12};

// Weights of the keypoints in the fits: the face's points sit less surely on the model's head.
double keypoint_weight(int k) { return k <= 4 ? 0.5 : 1.0; }

}  // namespace

void InitOptions::validate() const {
  if (!std::isfinite(height_m) || (height_m != 0.0 && (height_m < 0.5 || height_m > 2.5)))
    throw Error(fmt::format("height: {} m is not a person's height (0.5 to 2.5 m, or 0 to measure it)", height_m));
  if (!(min_confidence >= 0.0f && min_confidence < 1.0f))
    throw Error(fmt::format("init: min_confidence {} must be in [0, 1)", min_confidence));
  if (!(inlier_fraction > 0.0 && inlier_fraction < 1.0))
    throw Error(fmt::format("init: inlier_fraction {} must be in (0, 1)", inlier_fraction));
  if (yaw_seeds < 1 || yaw_seeds > 360) throw Error(fmt::format("init: yaw_seeds {} must be in [1, 360]", yaw_seeds));
  if (refined < 1 || refined > 100) throw Error(fmt::format("init: refined {} must be in [1, 100]", refined));
}

TriangulatedKeypoints triangulate_keypoints(std::span<const Camera> cameras, std::span<const KeypointSet> keypoints,
                                            const InitOptions& options) {
  if (cameras.size() != keypoints.size())
    throw Error(fmt::format("init: keypoints of {} views for {} cameras", keypoints.size(), cameras.size()));
  for (const Camera& c : cameras)
    if (c.orthographic) throw Error(fmt::format("init: camera '{}' is orthographic; triangulation needs perspective cameras", c.name));
  const std::size_t views = cameras.size();
  std::vector<double> threshold(views);
  for (std::size_t v = 0; v < views; ++v)
    threshold[v] = std::max(InitOptions::kMinInlierPixels, options.inlier_fraction * person_pixels(keypoints[v], options.min_confidence));

  TriangulatedKeypoints out;
  std::vector<glm::dvec2> points(views);
  std::vector<double> weights(views);
  for (int k = 0; k < kCocoKeypointCount; ++k) {
    std::vector<int> seen;
    for (std::size_t v = 0; v < views; ++v) {
      const Keypoint2D& d = keypoints[v][static_cast<std::size_t>(k)];
      weights[v] = d.confidence;
      if (d.confidence < options.min_confidence) continue;
      points[v] = normalised(cameras[v], d);
      seen.push_back(static_cast<int>(v));
    }
    // The views agreeing with X (in front of the camera, within the threshold) and their mean error.
    const auto agree = [&](const glm::dvec3& x, std::vector<int>& inliers) {
      inliers.clear();
      double sum = 0.0;
      for (const int v : seen) {
        const Camera& c = cameras[static_cast<std::size_t>(v)];
        if (c.to_camera(x).z <= 0.0) continue;
        const double e = glm::length(c.project_distorted(x) - pixel(keypoints[static_cast<std::size_t>(v)][static_cast<std::size_t>(k)]));
        if (e > threshold[static_cast<std::size_t>(v)]) continue;
        inliers.push_back(v);
        sum += e;
      }
      return inliers.empty() ? 0.0 : sum / static_cast<double>(inliers.size());
    };
    TriangulatedKeypoint best;
    std::vector<int> inliers;
    for (std::size_t i = 0; i < seen.size(); ++i)
      for (std::size_t j = i + 1; j < seen.size(); ++j) {
        const std::array<int, 2> pair{seen[i], seen[j]};
        const glm::dvec3 x = dlt(cameras, points, weights, pair);
        if (!std::isfinite(x.x)) continue;
        const double error = agree(x, inliers);
        if (inliers.size() < 2) continue;
        if (!best.valid || inliers.size() > best.views.size() || (inliers.size() == best.views.size() && error < best.error_px))
          best = {true, x, inliers, error};
      }
    if (best.valid) {   // refined from all the views that agree with the best pair
      const glm::dvec3 x = dlt(cameras, points, weights, best.views);
      if (std::isfinite(x.x)) {
        const double error = agree(x, inliers);
        if (inliers.size() >= best.views.size()) best = {true, x, inliers, error};
      }
    }
    out[static_cast<std::size_t>(k)] = best;
  }
  return out;
}

namespace {

double agreement(std::span<const Camera> cameras, std::span<const KeypointSet> people, const InitOptions& options) {
  const TriangulatedKeypoints points = triangulate_keypoints(cameras, people, options);
  double score = 0.0;
  for (int k = 0; k < kCocoKeypointCount; ++k)
    for (const int v : points[static_cast<std::size_t>(k)].views)
      score += people[static_cast<std::size_t>(v)][static_cast<std::size_t>(k)].confidence;
  return score;
}

}  // namespace

std::vector<KeypointSet> choose_people(std::span<const Camera> cameras, std::span<const std::vector<KeypointSet>> candidates,
                                       const InitOptions& options) {
  if (cameras.size() != candidates.size())
    throw Error(fmt::format("init: people of {} views for {} cameras", candidates.size(), cameras.size()));
  const std::size_t views = cameras.size();
  // Each view's most confident kMaxCandidates (a file may list thousands of people).
  std::vector<std::vector<KeypointSet>> kept;
  if (std::any_of(candidates.begin(), candidates.end(), [](const auto& c) { return c.size() > kMaxCandidates; })) {
    for (const auto& c : candidates) {
      kept.push_back(c);
      if (c.size() <= kMaxCandidates) continue;
      std::stable_sort(kept.back().begin(), kept.back().end(),
                       [](const KeypointSet& a, const KeypointSet& b) { return confidence_sum(a) > confidence_sum(b); });
      kept.back().resize(kMaxCandidates);
    }
    candidates = kept;
  }
  constexpr std::size_t kNone = std::numeric_limits<std::size_t>::max();   // the view left empty
  const auto people = [&](const std::vector<std::size_t>& at) {
    std::vector<KeypointSet> out(views);
    for (std::size_t v = 0; v < views; ++v)
      if (at[v] != kNone) out[v] = candidates[v][at[v]];
    return out;
  };
  const auto score = [&](const std::vector<std::size_t>& at) { return agreement(cameras, people(at), options); };
  std::vector<std::size_t> pick(views, kNone);
  if (views == 1) {   // the tallest in the image of those whose torso is seen, else the most confident
    const auto rank = [&](const KeypointSet& k) {
      const auto seen = [&](int i) { return k[static_cast<std::size_t>(i)].confidence >= options.min_confidence; };
      const bool torso = (seen(5) || seen(6)) && (seen(11) || seen(12));
      return std::pair{torso ? person_pixels(k, options.min_confidence) : 0.0, confidence_sum(k)};
    };
    for (std::size_t i = 0; i < candidates[0].size(); ++i)
      if (pick[0] == kNone || rank(candidates[0][i]) > rank(candidates[0][pick[0]])) pick[0] = i;
    return people(pick);
  }
  double combinations = 1.0;
  for (const auto& c : candidates) combinations *= static_cast<double>(std::max<std::size_t>(1, c.size()));
  for (std::size_t v = 0; v < views; ++v)
    if (!candidates[v].empty()) pick[v] = 0;
  if (combinations <= static_cast<double>(kMaxCombinations)) {
    std::vector<std::size_t> at = pick;
    double best = score(pick);
    for (;;) {   // every combination, counting through the views like digits
      std::size_t v = 0;
      for (; v < views; ++v) {
        if (at[v] == kNone) continue;
        if (++at[v] < candidates[v].size()) break;
        at[v] = 0;
      }
      if (v == views) break;
      if (const double s = score(at); s > best) best = s, pick = at;
    }
    return people(pick);
  }
  // Too many to score them all: from each of the kSeedPairs pairs of views and candidates that
  // agree best (a bystander seen in two views may agree better than the person in two), each
  // other view's candidate that agrees best with those chosen, then each view in turn changed
  // while that agrees better; the best of those ends.
  std::vector<std::pair<double, std::vector<std::size_t>>> seeds;
  for (std::size_t a = 0; a < views; ++a)
    for (std::size_t b = a + 1; b < views; ++b)
      for (std::size_t i = 0; i < candidates[a].size(); ++i)
        for (std::size_t j = 0; j < candidates[b].size(); ++j) {
          std::vector<std::size_t> at(views, kNone);
          at[a] = i, at[b] = j;
          seeds.emplace_back(score(at), std::move(at));
        }
  constexpr std::size_t kSeedPairs = 8;
  const auto by_score = [](const auto& x, const auto& y) { return x.first > y.first; };
  std::partial_sort(seeds.begin(), seeds.begin() + static_cast<std::ptrdiff_t>(std::min(kSeedPairs, seeds.size())), seeds.end(), by_score);
  seeds.resize(std::min(kSeedPairs, seeds.size()));
  double best = -1.0;
  for (auto& [pair_score, at] : seeds) {
    for (std::size_t v = 0; v < views; ++v) {
      if (at[v] != kNone || candidates[v].empty()) continue;
      double view_best = -1.0;
      std::size_t chosen = 0;
      for (std::size_t i = 0; i < candidates[v].size(); ++i) {
        at[v] = i;
        if (const double s = score(at); s > view_best) view_best = s, chosen = i;
      }
      at[v] = chosen;
    }
    double now = score(at);
    for (bool changed = true; changed;) {
      changed = false;
      for (std::size_t v = 0; v < views; ++v)
        for (std::size_t i = 0; i < candidates[v].size(); ++i) {
          if (i == at[v]) continue;
          std::vector<std::size_t> trial = at;
          trial[v] = i;
          if (const double s = score(trial); s > now) now = s, at = std::move(trial), changed = true;
        }
    }
    if (now > best) best = now, pick = at;
  }
  return people(pick);
}

const BvhFile& template_skeleton() {
  static const BvhFile bvh = parse_bvh(embedded::template_bvh, "data/init/template.bvh");
  return bvh;
}

BvhFile scaled_template(double scale) {
  BvhFile bvh = template_skeleton();
  const BodyModel body = build_body_model(bvh.skeleton);
  std::map<std::string, double> factor;
  for (const Segment& s : kSegments) factor[s.name] = scale;
  scale_template(bvh, body, factor, scale);
  return bvh;
}

double stature_m(const Skeleton& skeleton, const BodyModel& body, std::span<const double> frame) {
  const std::vector<glm::dvec3> m = humaneva_markers(skeleton, body, frame);
  const auto d = [&](int a, int b) { return glm::length(m[static_cast<std::size_t>(a)] - m[static_cast<std::size_t>(b)]); };
  const double legs = 0.5 * (d(5, 3) + d(3, 1) + d(6, 4) + d(4, 2));
  return legs + glm::length(0.5 * (m[1] + m[2]) - m[13]) + d(13, 14);
}

InitResult initialise_from_keypoints(std::span<const Camera> cameras, std::span<const KeypointSet> keypoints,
                                     const InitOptions& options, const BvhFile* skeleton, const std::filesystem::path& body_file,
                                     std::span<const std::vector<KeypointSet>> sizing_frames) {
  options.validate();
  const auto t0 = Clock::now();
  if (cameras.empty() || cameras.size() != keypoints.size())
    throw Error(fmt::format("init: keypoints of {} views for {} cameras", keypoints.size(), cameras.size()));
  const bool one_view = cameras.size() == 1;
  const float min_conf = options.min_confidence;
  nlohmann::json report = {{"method", "keypoints"}};

  TriangulatedKeypoints points;
  std::vector<glm::dvec3> xyz(kCocoKeypointCount, glm::dvec3(0.0));
  if (!one_view) {
    points = triangulate_keypoints(cameras, keypoints, options);
    for (int k = 0; k < kCocoKeypointCount; ++k) xyz[static_cast<std::size_t>(k)] = points[static_cast<std::size_t>(k)].position;
    nlohmann::json list = nlohmann::json::object();
    for (int k = 0; k < kCocoKeypointCount; ++k) {
      const auto& p = points[static_cast<std::size_t>(k)];
      nlohmann::json views = nlohmann::json::array();
      for (const int v : p.views) views.push_back(fmt::format("cam{}", v + 1));
      list[std::string(coco_keypoint_names()[static_cast<std::size_t>(k)])] =
          p.valid ? nlohmann::json{{"position", {p.position.x, p.position.y, p.position.z}}, {"views", views}, {"error_px", p.error_px}}
                  : nlohmann::json(nullptr);
    }
    report["triangulated"] = list;
  }
  const auto valid3 = [&](int k) { return points[static_cast<std::size_t>(k)].valid; };
  const auto seen2 = [&](int k) {
    return std::any_of(keypoints.begin(), keypoints.end(), [&](const KeypointSet& s) { return s[static_cast<std::size_t>(k)].confidence >= min_conf; });
  };
  // The torso fixes the body's placement and facing: three of the shoulders and hips are needed
  // (a side view hides the far shoulder or hip).
  std::vector<int> torso;
  std::string missing;
  for (const int k : kTorsoKeypoints) {
    if (one_view ? seen2(k) : valid3(k)) torso.push_back(k);
    else missing += fmt::format("{}{}", missing.empty() ? "" : " and the ", coco_keypoint_names()[static_cast<std::size_t>(k)]);
  }
  if (torso.size() < 3)
    throw PersonNotSeen(fmt::format("init: the {} are not {} (confidence ≥ {}), so the torso cannot be placed", missing,
                                    one_view ? "detected" : "seen consistently in two views", min_conf));

  // The skeleton: the given one as it is, or the template scaled to the person.
  BvhFile bvh = skeleton != nullptr ? *skeleton : template_skeleton();
  bvh.motion.values.resize(static_cast<std::size_t>(bvh.skeleton.channel_count));
  bvh.motion.frame_count = 1;
  BodyModel body = build_body_model(bvh.skeleton, body_file);
  if (skeleton == nullptr) {
    const KeypointModel model = default_keypoint_model(bvh.skeleton, body, bvh.motion.values);
    const auto rest = model_keypoints(bvh.skeleton, body, model, bvh.motion.values);
    const double template_height = stature_m(bvh.skeleton, body, bvh.motion.values);
    // The overall scale: the along-body segments' total length against the template's, over the
    // segments within -30/+40 % of their median ratio (one badly triangulated point spoils a
    // segment or two, not the median); each segment then by its own ratio (the side nearer the
    // overall scale) within -30/+40 % of it (people's proportions differ that much: the salsa
    // dancer's thighs are 0.75 of the template's against a 0.93 overall).
    // Each side's length is the median over this frame and the sizing frames that measure it:
    // a frame where few keypoints triangulate, or a pose that bends a keypoint off its joint,
    // then spoils one measurement of several.
    std::vector<TriangulatedKeypoints> frames_points;
    if (!one_view) {
      frames_points.push_back(points);
      for (const std::vector<KeypointSet>& more : sizing_frames) frames_points.push_back(triangulate_keypoints(cameras, more, options));
    }
    std::map<std::string, std::vector<double>> ratios;
    std::vector<double> along;
    std::vector<std::pair<double, double>> along_lengths;   // measured, template
    nlohmann::json segments = nlohmann::json::object();
    for (const Segment& s : kSegments) {
      const double t = *side_lengths(s, rest, [](int) { return true; })[0];
      std::array<std::vector<double>, 2> per_frame;
      for (const TriangulatedKeypoints& f : frames_points) {
        std::array<glm::dvec3, kCocoKeypointCount> p;
        for (int k = 0; k < kCocoKeypointCount; ++k) p[static_cast<std::size_t>(k)] = f[static_cast<std::size_t>(k)].position;
        const auto sides = side_lengths(s, p, [&](int k) { return f[static_cast<std::size_t>(k)].valid; });
        for (std::size_t i = 0; i < 2; ++i)
          if (sides[i]) per_frame[i].push_back(*sides[i]);
      }
      std::vector<double> m;
      for (const auto& lengths : per_frame)
        if (!lengths.empty()) m.push_back(median(lengths));
      segments[s.name] = {{"template_m", t}, {"measured_m", m}, {"frames", {per_frame[0].size(), per_frame[1].size()}}};
      for (const double length : m) {
        ratios[s.name].push_back(length / t);
        if (std::string_view(s.name) != "hips" && std::string_view(s.name) != "shoulders") {
          along.push_back(length / t);
          along_lengths.emplace_back(length, t);
        }
      }
    }
    double kept = 0.0, kept_template = 0.0;
    if (!along.empty()) {
      const double m = median(along);
      for (const auto& [length, t] : along_lengths)
        if (length / t >= 0.7 * m && length / t <= 1.4 * m) {
          kept += length;
          kept_template += t;
        }
    }
    const double height = options.height_m > 0.0 ? options.height_m
                          : kept_template == 0.0 ? InitOptions::kDefaultHeight
                                                 : template_height * kept / kept_template;
    const double overall = height / template_height;
    std::map<std::string, double> factor;
    for (const Segment& s : kSegments) {
      const auto r = ratios.find(s.name);
      if (r == ratios.end()) {
        factor[s.name] = overall;
        continue;
      }
      const double nearest = *std::min_element(r->second.begin(), r->second.end(), [&](double a, double b) {
        return std::abs(a - overall) < std::abs(b - overall);
      });
      factor[s.name] = std::clamp(nearest, 0.7 * overall, 1.4 * overall);
    }
    scale_template(bvh, body, factor, overall);
    body = build_body_model(bvh.skeleton, body_file);
    report["segments"] = segments;
    report["sizing_frames"] = frames_points.size();
    report["scale"] = overall;
    nlohmann::json f = nlohmann::json::object();
    for (const auto& [name, value] : factor) f[name] = value;
    report["segment_scale"] = f;
    report["skeleton"] = "template";
  } else {
    report["skeleton"] = "given";
  }
  const KeypointModel model = default_keypoint_model(bvh.skeleton, body, bvh.motion.values);
  PoseSpace pose = roberts22_pose_space(body, bvh.motion.values);
  std::vector<glm::dmat4> parts(body.parts.size());
  std::array<glm::dvec3, kCocoKeypointCount> at{};
  const auto pose_keypoints = [&](std::span<const double> frame) {
    body.part_transforms(bvh.skeleton, frame, parts);
    model_keypoints(model, parts, at);
  };

  // Residuals: against the 3D points (metres), or the keypoints' reprojections in every view
  // that sees them (and, with several views, agrees with the triangulation), in units of the
  // person's height in that image, so that near and far views weigh alike.
  std::vector<double> person_px(cameras.size());
  for (std::size_t v = 0; v < cameras.size(); ++v) person_px[v] = std::max(1.0, person_pixels(keypoints[v], min_conf));
  struct Observation {
    int keypoint, view;
    double weight;
  };
  std::vector<Observation> seen;
  for (int k = 0; k < kCocoKeypointCount; ++k)
    for (std::size_t v = 0; v < cameras.size(); ++v) {
      const Keypoint2D& d = keypoints[v][static_cast<std::size_t>(k)];
      if (d.confidence < min_conf) continue;
      // A triangulated keypoint by the views that agree on it; one that only this view sees (the
      // others hide it) by this view alone.
      const int seen_by = static_cast<int>(std::count_if(keypoints.begin(), keypoints.end(), [&](const KeypointSet& s) {
        return s[static_cast<std::size_t>(k)].confidence >= min_conf;
      }));
      if (!one_view && !(seen_by == 1 && !valid3(k))) {
        const auto& views = points[static_cast<std::size_t>(k)].views;
        if (std::find(views.begin(), views.end(), static_cast<int>(v)) == views.end()) continue;
      }
      seen.push_back({k, static_cast<int>(v), keypoint_weight(k) * std::sqrt(d.confidence) / person_px[v]});
    }
  const auto fit_points = [&](std::span<const int> which, std::span<const double> start, std::span<const int> free, int iterations) {
    const auto residuals = [&](std::span<const double> frame, std::span<double> r) {
      pose_keypoints(frame);
      for (std::size_t i = 0; i < which.size(); ++i) {
        const auto k = static_cast<std::size_t>(which[i]);
        const glm::dvec3 e = keypoint_weight(which[i]) * (at[k] - xyz[k]);
        for (int a = 0; a < 3; ++a) r[3 * i + static_cast<std::size_t>(a)] = e[a];
      }
    };
    MarkerFitOptions o;
    o.iterations = iterations;
    return fit_pose_least_squares(pose, 3 * static_cast<int>(which.size()), residuals, start, o, free);
  };
  const auto fit_images = [&](std::span<const Observation> obs, std::span<const double> start, std::span<const int> free, int iterations) {
    const auto residuals = [&](std::span<const double> frame, std::span<double> r) {
      pose_keypoints(frame);
      for (std::size_t i = 0; i < obs.size(); ++i) {
        const Camera& c = cameras[static_cast<std::size_t>(obs[i].view)];
        const glm::dvec3& p = at[static_cast<std::size_t>(obs[i].keypoint)];
        // Behind the camera: the distance to its image plane, in a person's height, as the error.
        const glm::dvec2 e = c.to_camera(p).z > 1e-3
                                 ? c.project_distorted(p) - pixel(keypoints[static_cast<std::size_t>(obs[i].view)][static_cast<std::size_t>(obs[i].keypoint)])
                                 : glm::dvec2(person_px[static_cast<std::size_t>(obs[i].view)] * (1.0 - c.to_camera(p).z));
        r[2 * i] = obs[i].weight * e.x;
        r[2 * i + 1] = obs[i].weight * e.y;
      }
    };
    MarkerFitOptions o;
    o.iterations = iterations;
    return fit_pose_least_squares(pose, 2 * static_cast<int>(obs.size()), residuals, start, o, free);
  };

  std::vector<double> start(static_cast<std::size_t>(pose.size()));
  pose.from_frame(bvh.motion.values, start);
  // One view: the torso placed on the ray through its detected keypoints' midpoint at the depth
  // where the body's height matches the image's.
  std::vector<Observation> torso_seen;
  for (const Observation& o : seen)
    if (std::find(kTorsoKeypoints.begin(), kTorsoKeypoints.end(), o.keypoint) != kTorsoKeypoints.end()) torso_seen.push_back(o);
  if (one_view) {
    const Camera& c = cameras[0];
    const KeypointSet& k = keypoints[0];
    glm::dvec2 middle(0.0);
    for (const int t : torso) middle += pixel(k[static_cast<std::size_t>(t)]) / static_cast<double>(torso.size());
    const double depth = c.fy * stature_m(bvh.skeleton, body, bvh.motion.values) / person_px[0];
    const Ray ray = c.ray(middle.x, middle.y);
    const glm::dvec3 goal = ray.origin + depth * ray.direction;
    const auto residuals = [&](std::span<const double> frame, std::span<double> r) {
      pose_keypoints(frame);
      glm::dvec3 centre(0.0);
      for (const int t : torso) centre += at[static_cast<std::size_t>(t)] / static_cast<double>(torso.size());
      const glm::dvec3 e = centre - goal;
      for (int a = 0; a < 3; ++a) r[static_cast<std::size_t>(a)] = e[a];
    };
    start = fit_pose_least_squares(pose, 3, residuals, start, {}, kTranslationDofs).params;
  }

  // The torso's placement from each seed: the base orientation and each root rotation DOF
  // turned by a quarter, half and three quarters (one of them is the yaw about the vertical).
  std::vector<std::vector<double>> seeds{start};
  for (int d = 3; d < 6; ++d)
    for (const double turn : {90.0, 180.0, 270.0}) {
      std::vector<double> s = start;
      s[static_cast<std::size_t>(d)] += turn;
      seeds.push_back(std::move(s));
    }
  struct Tried {
    PoseFit fit;
    int seed;
  };
  std::vector<Tried> tried;
  for (std::size_t s = 0; s < seeds.size(); ++s) {
    PoseFit f = one_view ? fit_images(torso_seen, seeds[s], kTranslationDofs, 5) : fit_points(torso, seeds[s], kTranslationDofs, 5);
    f = one_view ? fit_images(torso_seen, f.params, kRootDofs, 20) : fit_points(torso, f.params, kRootDofs, 20);
    tried.push_back({std::move(f), static_cast<int>(s)});
  }
  std::sort(tried.begin(), tried.end(), [](const Tried& a, const Tried& b) { return a.fit.cost < b.fit.cost; });
  // The whole body from the best three placements: the lowest cost wins.
  std::vector<int> all_points;
  for (int k = 0; k < kCocoKeypointCount; ++k)
    if (!one_view && valid3(k)) all_points.push_back(k);
  nlohmann::json seed_report = nlohmann::json::array();
  PoseFit best;
  best.cost = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < std::min<std::size_t>(3, tried.size()); ++i) {
    PoseFit f = one_view ? fit_images(seen, tried[i].fit.params, {}, 40) : fit_points(all_points, tried[i].fit.params, {}, 40);
    if (!one_view) f = fit_images(seen, f.params, {}, 20);
    else f.cost = fit_images(seen, f.params, {}, 1).cost;
    seed_report.push_back({{"seed", tried[i].seed}, {"torso_cost", tried[i].fit.cost}, {"cost", f.cost}});
    if (f.cost < best.cost) best = std::move(f);
  }
  report["seeds"] = seed_report;

  InitResult result;
  result.pose.skeleton = bvh;
  pose.to_frame(best.params, result.pose.skeleton.motion.values);
  result.pose.frame = result.pose.skeleton.motion.values;
  result.pose.source = "init";
  result.height_m = stature_m(result.pose.skeleton.skeleton, body, result.pose.frame);
  // The fit's reprojection error per view (pixels, the mean over the keypoints it used).
  pose_keypoints(result.pose.frame);
  result.keypoints = at;
  nlohmann::json views = nlohmann::json::array();
  for (std::size_t v = 0; v < cameras.size(); ++v) {
    double sum = 0.0;
    int n = 0;
    for (const Observation& o : seen)
      if (o.view == static_cast<int>(v)) {
        sum += glm::length(cameras[v].project_distorted(at[static_cast<std::size_t>(o.keypoint)]) -
                           pixel(keypoints[v][static_cast<std::size_t>(o.keypoint)]));
        ++n;
      }
    views.push_back({{"view", fmt::format("cam{}", v + 1)},
                     {"keypoints_used", n},
                     {"reprojection_px", n > 0 ? nlohmann::json(sum / n) : nlohmann::json(nullptr)},
                     {"person_px", person_px[v]}});
  }
  report["views"] = views;
  report["height_m"] = result.height_m;
  report["ms"] = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  result.report = std::move(report);
  return result;
}

}  // namespace hypotrack
