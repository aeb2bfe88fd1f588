#include "hypotrack/init/silhouette_init.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fmt/format.h>
#include <glm/gtc/matrix_transform.hpp>
#include <numeric>
#include <opencv2/core.hpp>

#include "hypotrack/init/pose_library.hpp"
#include "hypotrack/init/visual_hull.hpp"
#include "hypotrack/keypoints/model_keypoints.hpp"
#include "hypotrack/likelihood/appearance.hpp"
#include "hypotrack/likelihood/scorer.hpp"
#include "hypotrack/render/batch_setup.hpp"
#include "hypotrack/track/optimizer.hpp"
#include "hypotrack/track/search_space.hpp"
#include "hypotrack/util/error.hpp"
#include "hypotrack/util/limits.hpp"

namespace hypotrack {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

// Two refined candidates must differ by at least this mean marker distance, or the second is a
// near copy of the first (the next yaw seed, a neighbouring library pose).
constexpr double kDistinctCandidates = 0.15;
// Foregrounds that stand lower than this are not a whole person (InitOptions' shortest height).
constexpr double kShortestPerson = 0.5;
// The found pose's extent rescales the skeleton when it differs from the person's by more than this.
constexpr double kRescaleTolerance = 0.01;

glm::dmat4 turn_about_vertical(double degrees) {
  return glm::rotate(glm::dmat4(1.0), glm::radians(degrees), glm::dvec3(0.0, 1.0, 0.0));
}

// The yaw (degrees, about +Y from +Z towards +X) of a horizontal direction (x, z).
double yaw_of(const glm::dvec2& direction) { return glm::degrees(std::atan2(direction.x, direction.y)); }

// What the foregrounds say of where the person stands and how tall they are.
struct Standing {
  bool found = false;      // a hull, or one view's blob
  bool measured = false;   // the height is known (not with one view whose blob does not meet the floor)
  glm::dvec2 centre{0.0};  // the body's horizontal middle (x, z)
  double bottom = 0.0, top = 0.0;
  double facing = 0.0;     // a yaw the person may face (degrees): across the hull's axis, or at the one camera
  nlohmann::json report;
};

double extent(const Standing& s) { return s.top - s.bottom; }

Standing measure(std::span<const Camera> cameras, std::span<const ViewObservation> views, double height_m) {
  Standing s;
  if (cameras.size() >= 2) {
    const VisualHull hull = carve_visual_hull(cameras, views);
    s.report = {{"voxels", hull.voxels}, {"voxel_m", hull.voxel_m}};
    if (hull.voxels == 0) return s;
    s.found = s.measured = true;
    s.centre = {hull.centroid.x, hull.centroid.z};
    // The person stands on the floor: a hull that ends above it has lost the legs (a background
    // that holds them, trousers the colour of the ground) far more often than it shows a jump.
    s.bottom = std::min(hull.bottom_m, 0.0);
    s.top = hull.top_m;
    s.facing = yaw_of({-hull.axis.y, hull.axis.x});
    s.report.update({{"location", {hull.location.x, hull.location.y, hull.location.z}},
                     {"centroid", {hull.centroid.x, hull.centroid.y, hull.centroid.z}},
                     {"bottom_m", hull.bottom_m},
                     {"top_m", hull.top_m},
                     {"height_m", hull.height_m()},
                     {"axis", {hull.axis.x, hull.axis.y}},
                     {"major_m", hull.major_m},
                     {"minor_m", hull.minor_m}});
    return s;
  }
  const Camera& camera = cameras[0];
  const ForegroundBlob blob = largest_foreground_blob(views[0]);
  s.report = {{"blob_pixels", blob.pixels}, {"blob", {blob.x0, blob.y0, blob.x1, blob.y1}}};
  if (blob.pixels == 0) return s;
  s.found = true;
  const BlobOnFloor standing = blob_on_floor(camera, blob);
  glm::dvec3 at;
  if (standing.on_floor) {
    s.measured = true;
    at = standing.location;
    s.top = standing.top_m;
  } else {
    // The bottom ray misses the floor: the depth at which the height fills the blob.
    const Ray middle = camera.ray(0.5 * (blob.x0 + blob.x1), 0.5 * (blob.y0 + blob.y1));
    at = middle.origin + camera.fy * height_m / (blob.y1 - blob.y0) * middle.direction;
    s.bottom = at.y - 0.5 * height_m;
    s.top = at.y + 0.5 * height_m;
  }
  s.centre = {at.x, at.z};
  const glm::dvec3 eye = camera.centre();
  s.facing = yaw_of({eye.x - at.x, eye.z - at.z});
  s.report.update({{"on_floor", standing.on_floor}, {"location", {at.x, at.y, at.z}}, {"bottom_m", s.bottom}, {"top_m", s.top}});
  return s;
}

// A pose's silhouettes in every camera (255 inside), as observations of the foreground only.
struct Silhouettes {
  std::vector<cv::Mat> masks;
  std::vector<ViewObservation> views;
};
Silhouettes silhouettes(Renderer& renderer, const Skeleton& skeleton, const BodyModel& body, std::span<const double> frame,
                        std::span<const Camera> cameras) {
  BatchResult result;
  renderer.render(label_request(skeleton, body, frame, cameras), result);
  Silhouettes s;
  for (std::size_t v = 0; v < cameras.size(); ++v) {
    const cv::Mat labels(cameras[v].height, cameras[v].width, CV_32S, result.labels.data() + result.image_offsets[v]);
    s.masks.push_back(labels != 0);
  }
  for (const cv::Mat& m : s.masks)
    s.views.push_back({m.cols, m.rows, {}, std::span<const std::uint8_t>(m.data, m.total()), {}});
  return s;
}

// The skeleton searched, at one scale: its body, pose and search spaces, and a scorer of the
// frame's image cues (no p_dynamic: there is no appearance model before the first pose). Scorer
// holds references into it, so it stays where it is built.
struct Searched {
  BvhFile bvh;
  BodyModel body;
  PoseSpace pose;
  SearchSpace space;
  int root = 0;
  LikelihoodConfig config;
  AppearanceModel appearance;
  std::unique_ptr<Scorer> scorer;

  Searched(BvhFile skeleton, const fs::path& mapping, Renderer& renderer, const LikelihoodConfig& likelihood,
           std::span<const Camera> cameras, std::span<const ViewObservation> views)
      : bvh(std::move(skeleton)), config(likelihood) {
    bvh.motion.values.resize(static_cast<std::size_t>(bvh.skeleton.channel_count));
    bvh.motion.frame_count = 1;
    body = build_body_model(bvh.skeleton, mapping);
    pose = roberts22_pose_space(body, bvh.motion.values);
    space = roberts_search_space(pose, bvh.skeleton, body);
    root = root_joint(pose, bvh.skeleton);
    config.dynamic_weight = 0.0;
    appearance = AppearanceModel(config.appearance);
    scorer = std::make_unique<Scorer>(renderer, bvh.skeleton, body, config, &pose);
    scorer->set_frame(cameras, views, appearance);
  }
  std::size_t channels() const { return static_cast<std::size_t>(bvh.skeleton.channel_count); }
  std::vector<double> frame(std::span<const double> params) const {
    std::vector<double> out(channels());
    pose.to_frame(params, out);
    return out;
  }
  std::vector<glm::dvec3> markers(std::span<const double> frame) const { return humaneva_markers(bvh.skeleton, body, frame); }
  // The skeleton's own frame facing `yaw` with its pelvis over `centre` (x, z).
  std::vector<double> standing(const glm::dvec2& centre, double yaw) const {
    std::vector<double> f = bvh.motion.values;
    face_forward(bvh.skeleton, body, root, f);
    const glm::dvec3 pelvis = markers(f)[0];
    move_figure(bvh.skeleton, root,
                glm::translate(glm::dmat4(1.0), glm::dvec3(centre.x, 0.0, centre.y)) * turn_about_vertical(yaw) *
                    glm::translate(glm::dmat4(1.0), glm::dvec3(-pelvis.x, 0.0, -pelvis.z)),
                f);
    return f;
  }
  // The tracker's coarse-to-fine search from `start` (channel values), as one frame's step.
  std::pair<std::vector<double>, OptimizerSummary> refine(std::span<const double> start, std::uint64_t seed) {
    const auto C = channels();
    const auto n = static_cast<std::size_t>(space.dims);
    std::vector<double> x(n), scratch;
    pose.from_frame(start, x);
    space.clamp(x);
    const BatchObjective objective = [&](std::span<const double> params, std::span<double> out) {
      scratch.resize(out.size() * C);
      for (std::size_t i = 0; i < out.size(); ++i) pose.to_frame(params.subspan(i * n, n), std::span<double>(scratch).subspan(i * C, C));
      scorer->score(scratch, out);
    };
    TrackState state = initial_track_state(x, seed);
    const OptimizerSummary summary = make_optimizer("c2f")->step(space, objective, state);
    return {frame(state.estimate), summary};
  }
};

}  // namespace

InitResult initialise_from_silhouettes(Renderer& renderer, std::span<const Camera> cameras, std::span<const ViewObservation> views,
                                       const LikelihoodConfig& likelihood, const InitOptions& options, const BvhFile* skeleton,
                                       const fs::path& body_file) {
  options.validate();
  const auto t0 = Clock::now();
  if (cameras.empty() || cameras.size() != views.size())
    throw Error(fmt::format("init: {} views for {} cameras", views.size(), cameras.size()));
  nlohmann::json report = {{"method", "visual hull"}};
  nlohmann::json stage_ms = nlohmann::json::object();

  // Where the person stands.
  const double given_height = options.height_m > 0.0 ? options.height_m : InitOptions::kDefaultHeight;
  const Standing person = measure(cameras, views, given_height);
  if (!person.found) {
    const std::string blank = views_without_foreground(cameras, views);
    throw PersonNotSeen(
        !blank.empty() ? fmt::format("init: no foreground in {}", blank)
        : cameras.size() >= 2
            ? fmt::format("init: the foregrounds of the {} views do not meet (an empty visual hull)", cameras.size())
            : fmt::format("init: no foreground blob in camera 1 ('{}')", cameras[0].name));
  }
  if (person.measured && extent(person) < kShortestPerson)
    throw PersonNotSeen(fmt::format("init: the {} is {:.2f} m tall, too short for a person (the foregrounds hold little of them)",
                                    cameras.size() >= 2 ? "visual hull" : "foreground blob", extent(person)));
  report[cameras.size() >= 2 ? "hull" : "blob"] = person.report;
  nlohmann::json per_view = nlohmann::json::array();
  for (std::size_t v = 0; v < views.size(); ++v) {
    const cv::Mat fg(views[v].height, views[v].width, CV_8U, const_cast<std::uint8_t*>(views[v].foreground.data()));
    per_view.push_back({{"view", fmt::format("cam{}", v + 1)}, {"foreground_pixels", cv::countNonZero(fg >= VisualHullOptions{}.foreground)}});
  }
  report["views"] = per_view;
  stage_ms["measure"] = ms_since(t0);

  // The skeleton: the given one, or the template scaled so that, standing where the person is and
  // measured the same way from its own silhouettes, it is as tall.
  const auto t1 = Clock::now();
  const fs::path mapping = skeleton != nullptr ? body_file : fs::path();
  const auto model_of = [&](const Searched& m, std::span<const double> frame) {
    return measure(cameras, silhouettes(renderer, m.bvh.skeleton, m.body, frame, cameras).views, given_height);
  };
  auto model = std::make_unique<Searched>(skeleton != nullptr ? *skeleton : template_skeleton(), mapping, renderer, likelihood, cameras, views);
  const Standing standing = model_of(*model, model->standing(person.centre, person.facing));
  if (!standing.found) throw Error("init: the skeleton standing where the person is projects into no view");
  report["model_standing"] = standing.report;
  // The template is rescaled from the found pose's own silhouettes, below, unless the height is given.
  const bool rescale = skeleton == nullptr && options.height_m == 0.0 && person.measured;
  double scale = 1.0;
  if (skeleton == nullptr) {
    scale = rescale ? extent(person) / extent(standing) : given_height / stature_m(model->bvh.skeleton, model->body, model->bvh.motion.values);
    model = std::make_unique<Searched>(scaled_template(scale), mapping, renderer, likelihood, cameras, views);
  }
  report["skeleton"] = skeleton != nullptr ? "given" : "template";
  stage_ms["scale"] = ms_since(t1);

  // The library, retargeted onto that skeleton.
  const auto t2 = Clock::now();
  const std::vector<fs::path> motions = options.pose_motions.empty() ? default_pose_motions() : options.pose_motions;
  const std::vector<LibraryPose> library = build_pose_library(model->bvh.skeleton, model->body, model->pose, motions);
  stage_ms["library"] = ms_since(t2);
  nlohmann::json motion_names = nlohmann::json::array();
  for (const fs::path& m : motions) motion_names.push_back(m.filename().string());
  report["pose_library"] = {{"motions", motion_names}, {"poses", library.size()}};
  report["yaw_seeds"] = options.yaw_seeds;

  // Every pose at every yaw seed on the person's place, scored in one batch.
  const auto t3 = Clock::now();
  const std::size_t C = model->channels();
  const std::size_t count = library.size() * static_cast<std::size_t>(options.yaw_seeds);
  check_limit("init: hypotheses of the pose library times the yaw seeds", static_cast<long long>(count), kMaxHypotheses);
  check_memory(fmt::format("init: a batch of {} hypotheses x {} views", count, cameras.size()),
               batch_bytes(static_cast<double>(count), static_cast<int>(cameras.size()), static_cast<int>(model->body.parts.size()),
                           static_cast<int>(model->bvh.skeleton.joints.size()), model->bvh.skeleton.channel_count,
                           static_cast<int>(model->body.parts.size())));
  // The ankles' height above the model's lowest point, standing: where they go above the person's.
  const std::vector<glm::dvec3> standing_markers = model->markers(model->standing(person.centre, person.facing));
  const double ankle_height = std::min(standing_markers[5].y, standing_markers[6].y) - scale * standing.bottom;
  std::vector<double> frames(count * C), yaws(count);
  for (std::size_t p = 0; p < library.size(); ++p) {
    const std::vector<double> facing_z = model->frame(library[p].params);
    const std::vector<glm::dvec3> m = model->markers(facing_z);
    glm::dvec3 middle(0.0);
    for (const glm::dvec3& q : m) middle += q / static_cast<double>(m.size());
    const double ankles = std::min(m[5].y, m[6].y);
    for (int k = 0; k < options.yaw_seeds; ++k) {
      const std::size_t h = p * static_cast<std::size_t>(options.yaw_seeds) + static_cast<std::size_t>(k);
      yaws[h] = person.facing + 360.0 * k / options.yaw_seeds;
      const glm::dmat4 turn = turn_about_vertical(yaws[h]);
      const glm::dvec3 turned(turn * glm::dvec4(middle, 1.0));
      const glm::dvec3 shift(person.centre.x - turned.x, person.bottom + ankle_height - ankles, person.centre.y - turned.z);
      const std::span<double> frame(frames.data() + h * C, C);
      std::copy(facing_z.begin(), facing_z.end(), frame.begin());
      move_figure(model->bvh.skeleton, model->root, glm::translate(glm::dmat4(1.0), shift) * turn, frame);
    }
  }
  std::vector<double> scores(count);
  model->scorer->score(frames, scores);
  stage_ms["search"] = ms_since(t3);

  // The best hypotheses unlike one another, each refined by coarse-to-fine search; the best wins.
  const auto t4 = Clock::now();
  const auto hypothesis = [&](std::size_t h) { return std::span<const double>(frames.data() + h * C, C); };
  std::vector<std::size_t> order(count);
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return scores[a] > scores[b]; });
  std::vector<std::size_t> picked;
  std::vector<std::vector<glm::dvec3>> picked_markers;
  for (const std::size_t h : order) {
    if (static_cast<int>(picked.size()) == options.refined) break;
    const std::vector<glm::dvec3> m = model->markers(hypothesis(h));
    if (std::any_of(picked_markers.begin(), picked_markers.end(), [&](const auto& q) { return mean_marker_distance(m, q) < kDistinctCandidates; }))
      continue;
    picked.push_back(h);
    picked_markers.push_back(m);
  }
  nlohmann::json candidates = nlohmann::json::array();
  std::vector<double> best;
  double best_score = -std::numeric_limits<double>::infinity();
  for (const std::size_t h : picked) {
    const auto [refined, summary] = model->refine(hypothesis(h), options.seed);
    const LibraryPose& from = library[h / static_cast<std::size_t>(options.yaw_seeds)];
    candidates.push_back({{"motion", from.motion},
                          {"frame", from.frame},
                          {"mirrored", from.mirrored},
                          {"yaw_deg", std::remainder(yaws[h], 360.0)},
                          {"score", scores[h]},
                          {"refined_score", summary.best_score},
                          {"evaluations", summary.evaluations}});
    if (summary.best_score > best_score) {
      best_score = summary.best_score;
      best = refined;
    }
  }
  // Every candidate's search scored nothing finite (no view's cues say anything of it).
  if (best.empty()) throw PersonNotSeen("init: no pose of the library scores under the image cues");
  report["hypotheses"] = count;
  report["candidates"] = candidates;
  stage_ms["refine"] = ms_since(t4);

  // The found pose measured as the person was: its own extent sets the scale (the template's
  // standing one does not where the person crouches or raises an arm above the head); the pose
  // moves to the new skeleton, its pelvis kept over the same place at the scaled height, and is
  // refined once more.
  if (rescale) {
    const auto t5 = Clock::now();
    const Standing found = model_of(*model, best);
    const double rescaled = scale * extent(person) / extent(found);
    report["model_found"] = found.report;
    if (found.found && std::abs(rescaled / scale - 1.0) > kRescaleTolerance) {
      const glm::dvec3 pelvis = model->markers(best)[0];
      model = std::make_unique<Searched>(scaled_template(rescaled), mapping, renderer, likelihood, cameras, views);
      std::vector<double> moved = best;
      const glm::dvec3 target(pelvis.x, person.bottom + (pelvis.y - person.bottom) * rescaled / scale, pelvis.z);
      move_figure(model->bvh.skeleton, model->root, glm::translate(glm::dmat4(1.0), target - model->markers(moved)[0]), moved);
      const auto [refined, summary] = model->refine(moved, options.seed);
      report["rescaled"] = {{"scale", rescaled}, {"refined_score", summary.best_score}, {"evaluations", summary.evaluations}};
      best = refined;
      scale = rescaled;
    }
    stage_ms["rescale"] = ms_since(t5);
  }
  report["scale"] = scale;

  InitResult result;
  result.pose.skeleton = model->bvh;
  result.pose.skeleton.motion.values = best;
  result.pose.frame = best;
  result.pose.source = "init";
  result.height_m = stature_m(model->bvh.skeleton, model->body, best);
  const Skeleton& s = model->bvh.skeleton;
  const auto keypoints = model_keypoints(s, model->body, default_keypoint_model(s, model->body, model->bvh.motion.values), best);
  std::copy(keypoints.begin(), keypoints.end(), result.keypoints.begin());
  report["height_m"] = result.height_m;
  report["stage_ms"] = stage_ms;
  report["ms"] = ms_since(t0);
  result.report = std::move(report);
  return result;
}

}  // namespace hypotrack
