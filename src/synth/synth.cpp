#include "hypotrack/synth/synth.hpp"

#include <fmt/format.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <numbers>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <random>

#include "hypotrack/io/bvh.hpp"
#include "hypotrack/io/calibration.hpp"
#include "hypotrack/io/frames.hpp"
#include "hypotrack/model/auto_mapping.hpp"
#include "hypotrack/model/body_model.hpp"
#include "hypotrack/io/frames.hpp"
#include "hypotrack/util/atomic_file.hpp"
#include "hypotrack/util/error.hpp"
#include "hypotrack/util/limits.hpp"
#include "hypotrack/util/paths.hpp"
#include "hypotrack/util/temp_folder.hpp"

namespace hypotrack {
namespace {

constexpr int kBlurSamples = 3;
constexpr std::size_t kNoiseTable = std::size_t{1} << 20;

std::optional<cv::Vec3b> parse_colour(const std::string& text) {
  if (text.size() != 7 || text[0] != '#') return std::nullopt;
  unsigned rgb = 0;
  for (std::size_t i = 1; i < 7; ++i) {
    const char c = static_cast<char>(std::tolower(static_cast<unsigned char>(text[i])));
    if (!std::isxdigit(static_cast<unsigned char>(c))) return std::nullopt;
    rgb = rgb * 16 + static_cast<unsigned>(c <= '9' ? c - '0' : c - 'a' + 10);
  }
  return cv::Vec3b(static_cast<std::uint8_t>(rgb & 0xFF), static_cast<std::uint8_t>((rgb >> 8) & 0xFF),
                   static_cast<std::uint8_t>(rgb >> 16));   // BGR
}

// A background per camera: a flat colour, a still image or a looping video, as 8-bit BGR.
class Background {
public:
  Background(const std::string& spec, const Camera& camera, int camera_index) : size_(camera.width, camera.height) {
    if (const auto colour = parse_colour(spec)) {
      still_ = cv::Mat(size_, CV_8UC3, cv::Scalar((*colour)[0], (*colour)[1], (*colour)[2]));
      return;
    }
    path_ = spec;
    const VideoInfo info = probe_video(path_);
    if (info.frame_count <= 1) {
      still_ = convert(read_video_frame(path_, 0));
      return;
    }
    // Each view starts at another point of the video, so the views' backgrounds differ.
    reader_ = std::make_unique<VideoReader>(path_);
    skip_ = (camera_index * 97) % info.frame_count;
  }

  void next(cv::Mat& out) {
    if (!still_.empty()) {
      still_.copyTo(out);
      return;
    }
    cv::Mat frame;
    while (skip_ > 0 && reader_->read(frame)) --skip_;
    if (!reader_->read(frame)) {   // loop
      reader_ = std::make_unique<VideoReader>(path_);
      if (!reader_->read(frame)) throw Error(fmt::format("{}: no frames to read", path_.string()));
    }
    convert(frame).copyTo(out);
  }

private:
  cv::Mat convert(const cv::Mat& bgr) const {
    cv::Mat resized;
    if (bgr.size() == size_) resized = bgr;
    else cv::resize(bgr, resized, size_, 0, 0, cv::INTER_AREA);
    return resized;
  }

  cv::Size size_;
  std::filesystem::path path_;
  cv::Mat still_;
  std::unique_ptr<VideoReader> reader_;
  int skip_ = 0;
};

// Channel values between two frames; rotations along the shorter way round.
void interpolate(const Skeleton& skeleton, std::span<const double> a, std::span<const double> b, double t,
                 std::vector<double>& out) {
  out.assign(a.begin(), a.end());
  for (const auto& joint : skeleton.joints)
    for (std::size_t c = 0; c < joint.channels.size(); ++c) {
      const std::size_t i = static_cast<std::size_t>(joint.first_channel) + c;
      double d = b[i] - a[i];
      if (is_rotation(joint.channels[c])) d = std::remainder(d, 360.0);
      out[i] = a[i] + t * d;
    }
}

std::map<std::string, double> parse_shape(const std::string& text, const std::vector<std::string>& names) {
  std::map<std::string, double> shape;
  std::size_t pos = 0;
  while (pos < text.size()) {
    std::size_t end = text.find(',', pos);
    if (end == std::string::npos) end = text.size();
    const std::string item = text.substr(pos, end - pos);
    const std::size_t eq = item.find('=');
    const std::string name = item.substr(0, eq);
    if (std::find(names.begin(), names.end(), name) == names.end())
      throw Error(fmt::format("--shape: unknown morph target '{}' (known: {})", name, fmt::join(names, ", ")));
    double w = 1.0;
    if (eq != std::string::npos) {
      try {
        w = std::stod(item.substr(eq + 1));
      } catch (const std::exception&) {
        throw Error(fmt::format("--shape: '{}' needs a number after '='", item));
      }
    }
    if (!(w >= 0.0 && w <= 1.0)) throw Error(fmt::format("--shape: the weight of '{}' must be in [0, 1]", name));
    shape[name] = w;
    pos = end + 1;
  }
  return shape;
}

glm::vec3 pick_colour(std::mt19937_64& rng) {
  // A small palette of fabric colours (RGB), so that colour bins see real contrasts.
  static const std::array<glm::vec3, 10> palette{
      glm::vec3(0.75f, 0.1f, 0.1f), glm::vec3(0.1f, 0.25f, 0.7f), glm::vec3(0.1f, 0.5f, 0.2f), glm::vec3(0.9f, 0.8f, 0.2f),
      glm::vec3(0.9f, 0.9f, 0.88f), glm::vec3(0.12f, 0.12f, 0.14f), glm::vec3(0.5f, 0.3f, 0.6f), glm::vec3(0.95f, 0.5f, 0.1f),
      glm::vec3(0.3f, 0.6f, 0.8f), glm::vec3(0.45f, 0.35f, 0.25f)};
  return palette[rng() % palette.size()];
}

Clothing choose_clothing(std::mt19937_64& rng) {
  static const std::array<const char*, 3> patterns{"plain", "stripes", "checks"};
  Clothing c;
  c.shirt_pattern = patterns[rng() % 3];
  c.trousers_pattern = rng() % 4 == 0 ? "checks" : "plain";
  c.short_sleeves = rng() % 2 == 0;
  c.period_m = 0.04 + 0.01 * static_cast<double>(rng() % 5);
  c.shirt = {pick_colour(rng), pick_colour(rng)};
  do c.shirt[1] = pick_colour(rng);
  while (c.shirt[1] == c.shirt[0]);
  c.trousers = {pick_colour(rng), pick_colour(rng)};
  static const std::array<glm::vec3, 4> skins{glm::vec3(0.92f, 0.75f, 0.62f), glm::vec3(0.78f, 0.57f, 0.42f),
                                              glm::vec3(0.55f, 0.38f, 0.26f), glm::vec3(0.36f, 0.24f, 0.16f)};
  c.skin = skins[rng() % skins.size()];
  return c;
}

nlohmann::json colour_json(const glm::vec3& c) { return {c.r, c.g, c.b}; }

// The point nearest to every camera's optical axis (least squares): where a calibration looks.
glm::dvec3 convergence_point(const std::vector<Camera>& cameras) {
  glm::dmat3 a(0.0);
  glm::dvec3 b(0.0);
  for (const Camera& c : cameras) {
    const glm::dvec3 d = glm::normalize(glm::transpose(c.R)[2]);
    const glm::dmat3 p = glm::dmat3(1.0) - glm::outerProduct(d, d);
    a += p;
    b += p * c.centre();
  }
  if (std::abs(glm::determinant(a)) < 1e-9) throw Error("--calib: the cameras' axes are parallel; no common point to place the subject");
  return glm::inverse(a) * b;
}

// Moves the root's position channels by `shift` metres (world axes).
void shift_root(BvhFile& bvh, const glm::dvec3& shift) {
  const Joint& root = bvh.skeleton.joints.at(0);
  const glm::dvec3 file = glm::transpose(bvh.skeleton.units.rotation) * shift / bvh.skeleton.units.scale;
  bool moved = false;
  for (std::size_t c = 0; c < root.channels.size(); ++c) {
    if (is_rotation(root.channels[c])) continue;
    const int axis = static_cast<int>(root.channels[c]) - static_cast<int>(Channel::Xposition);
    for (int k = 0; k < bvh.motion.frame_count; ++k) bvh.motion.frame(k)[static_cast<std::size_t>(root.first_channel) + c] += file[axis];
    moved = true;
  }
  if (!moved) throw Error("the BVH root has no position channels, so the subject cannot be placed in the calibrated views");
}

}  // namespace

void SynthOptions::validate() const {
  if (bvh.empty()) throw Error("synth: --bvh is required");
  if (out.empty()) throw Error("synth: --out is required");
  if (calib.empty() && (cameras < 1 || cameras > kMaxViews))
    throw Error(fmt::format("synth: --cameras {} must be 1..{}", cameras, kMaxViews));
  if (calib.empty() && (width < 16 || height < 16 || width > kMaxSynthSide || height > kMaxSynthSide))
    throw Error(fmt::format("synth: --size {}x{} must be 16..{} each way", width, height, kMaxSynthSide));
  if (!(noise >= 0.0 && noise <= 100.0)) throw Error(fmt::format("synth: --noise {} must be in [0, 100]", noise));
  if (empty_frames < 0) throw Error("synth: --empty-frames must not be negative");
  check_limit("synth: --empty-frames", empty_frames, kMaxFrames);
  if (jpeg_quality < 0 || jpeg_quality > 100) throw Error(fmt::format("synth: --jpeg {} must be 1..100, or 0 for none", jpeg_quality));
  if (background.empty()) throw Error("synth: --background must be a colour (#rrggbb) or a file");
  parse_frame_range(frames);
}

std::vector<Camera> place_cameras(int count, int width, int height, const glm::dvec3& centre, double radius) {
  std::vector<Camera> cameras;
  const double distance = radius + 4.0;
  for (int k = 0; k < count; ++k) {
    const double a = 2.0 * std::numbers::pi * k / count + 0.35;   // off the skeleton's axes
    const glm::dvec3 eye = glm::dvec3(centre.x, 0.0, centre.z) + glm::dvec3(distance * std::sin(a), 1.6, distance * std::cos(a));
    Camera c = look_at_camera(width, height, eye, glm::dvec3(centre.x, 0.95, centre.z), 2.0 + 1.2 * radius, 0.9);
    c.name = fmt::format("cam{}", k + 1);
    cameras.push_back(c);
  }
  return cameras;
}

std::vector<Garment> garments(const HumanMesh& mesh, bool short_sleeves) {
  std::vector<Garment> bone_garment(mesh.bones.size(), Garment::Skin);
  for (std::size_t b = 0; b < mesh.bones.size(); ++b) {
    const std::string& n = mesh.bones[b].name;
    const auto is = [&](const char* prefix) { return n.starts_with(prefix); };
    if (is("foot") || is("toe")) bone_garment[b] = Garment::Shoes;
    else if (is("root") || is("pelvis") || is("upperleg") || is("lowerleg") || is("spine05")) bone_garment[b] = Garment::Trousers;
    else if (is("spine") || is("clavicle") || is("shoulder") || is("upperarm") || is("breast")) bone_garment[b] = Garment::Shirt;
    else if (is("lowerarm")) bone_garment[b] = short_sleeves ? Garment::Skin : Garment::Shirt;
  }
  std::vector<Garment> out;
  out.reserve(mesh.triangles.size());
  for (const auto& t : mesh.triangles) {
    const auto& w = mesh.weights[t.x];
    const auto best = std::max_element(w.begin(), w.end(), [](const auto& a, const auto& b) { return a.second < b.second; });
    out.push_back(bone_garment[static_cast<std::size_t>(best->first)]);
  }
  return out;
}

SynthSummary run_synth(const SynthOptions& options, const std::function<void(int, int)>& progress) {
  options.validate();
  // Output through a temporary folder beside --out, checked before any work.
  OutputFolder folder(options.out, "synth", options.force);
  const std::filesystem::path mesh_dir = options.mesh_dir.empty() ? data_dir() / "mesh" / "makehuman" : options.mesh_dir;
  const std::filesystem::path retarget_file = options.retarget.empty() ? data_dir() / "synth" / "retarget.yaml" : options.retarget;

  const BvhFile source = read_bvh(options.bvh);
  const std::vector<int> indices = frame_indices(parse_frame_range(options.frames), source.motion.frame_count, options.bvh.string());
  const std::string family = detect_skeleton_family(source.skeleton);
  const int step = indices.size() > 1 ? indices[1] - indices[0] : 1;
  const BvhFile selected = select_frames(source, indices.front(), indices.back(), step, options.bvh);

  // Truth: the rendered slice, after `empty_frames` copies of its first frame (no person is drawn
  // in those), so that truth frame k is video frame k.
  BvhFile truth = selected;
  truth.motion.frame_count = selected.motion.frame_count + options.empty_frames;
  truth.motion.values.clear();
  for (int k = 0; k < options.empty_frames; ++k)
    truth.motion.values.insert(truth.motion.values.end(), selected.motion.frame(0).begin(), selected.motion.frame(0).end());
  truth.motion.values.insert(truth.motion.values.end(), selected.motion.values.begin(), selected.motion.values.end());

  // Cameras, and where the subject goes.
  const BodyModel body = build_body_model(truth.skeleton);
  std::vector<glm::dvec3> pelvis(static_cast<std::size_t>(truth.motion.frame_count));
  for (int k = 0; k < truth.motion.frame_count; ++k) pelvis[static_cast<std::size_t>(k)] = humaneva_markers(truth.skeleton, body, truth.motion.frame(k))[0];
  glm::dvec3 lo = pelvis[0], hi = pelvis[0];
  for (const auto& p : pelvis) lo = glm::min(lo, p), hi = glm::max(hi, p);
  const glm::dvec3 centre = 0.5 * (lo + hi);
  std::vector<Camera> cameras;
  if (!options.calib.empty()) {
    cameras = options.calib.extension() == ".yaml" || options.calib.extension() == ".yml" ? read_calibration(options.calib)
                                                                                          : import_qualisys(options.calib);
    for (auto& c : cameras) {
      c.distortion = {};   // the renders are ideal pinhole images
      if (c.width > kMaxSynthSide || c.height > kMaxSynthSide)
        throw Error(fmt::format("{}: camera '{}' is {}x{}; synth's MP4 views are at most {} each way", options.calib.string(),
                                c.name, c.width, c.height, kMaxSynthSide));
    }
    const glm::dvec3 target = convergence_point(cameras);
    shift_root(truth, glm::dvec3(target.x - centre.x, 0.0, target.z - centre.z));
  } else {
    const double radius = std::max(0.5 * glm::length(glm::dvec2(hi.x - lo.x, hi.z - lo.z)), 0.3);
    cameras = place_cameras(options.cameras, options.width, options.height, centre, radius);
  }

  // Subject: shape and clothing from the seed (one generator, drawn in a fixed order).
  std::mt19937_64 rng(options.seed);
  HumanMesh mesh = load_human_mesh(mesh_dir);
  const std::vector<std::string> targets = morph_target_names(mesh_dir);
  std::map<std::string, double> shape;
  if (!options.shape.empty()) {
    shape = parse_shape(options.shape, targets);
  } else if (!targets.empty()) {
    shape[targets[rng() % targets.size()]] = 0.4 + 0.6 * static_cast<double>(rng() % 1000) / 999.0;
    shape[targets[rng() % targets.size()]] += 0.5 * static_cast<double>(rng() % 1000) / 999.0;
    for (auto& [name, w] : shape) w = std::min(w, 1.0);
  }
  for (const auto& [name, w] : shape) apply_morph_target(mesh, mesh_dir, name, w);
  const Clothing clothing = choose_clothing(rng);
  const RetargetMapping mapping = family == kAutoFamily ? automatic_retarget_mapping(source.skeleton, source.motion.values)
                                                        : read_retarget_mapping(retarget_file, family);
  const int first = options.empty_frames;
  const SkinnedBody skinned(mesh, truth.skeleton, mapping, source.motion.frame(0));
  std::vector<glm::vec3> rest_f(skinned.fitted_rest().begin(), skinned.fitted_rest().end());
  MeshRenderer renderer(mesh.triangles, rest_f, garments(mesh, clothing.short_sleeves), clothing);

  const std::filesystem::path& tmp = folder.path();
  {
    write_calibration(tmp / "calib.yaml", cameras);
    write_bvh(tmp / "truth.bvh", truth);
    write_file_atomic(tmp / "markers.jsonl", [&](std::ostream& s) {
      const auto names = humaneva_marker_names();
      for (int k = first; k < truth.motion.frame_count; ++k) {
        const auto markers = humaneva_markers(truth.skeleton, body, truth.motion.frame(k));
        nlohmann::ordered_json m;
        for (std::size_t i = 0; i < names.size(); ++i) {
          const auto r = [](double x) { return std::round(x * 1e6) / 1e6; };
          m[std::string(names[i])] = {r(markers[i].x), r(markers[i].y), r(markers[i].z)};
        }
        s << nlohmann::ordered_json{{"frame", k}, {"markers", m}}.dump() << '\n';
      }
    });

    const double fps = 1.0 / truth.motion.frame_time;
    const int fourcc = cv::VideoWriter::fourcc('m', 'p', '4', 'v');
    const int views = static_cast<int>(cameras.size());
    std::vector<cv::VideoWriter> writers(static_cast<std::size_t>(views));
    std::vector<std::unique_ptr<Background>> backgrounds;
    for (int c = 0; c < views; ++c) {
      const Camera& cam = cameras[static_cast<std::size_t>(c)];
      const auto path = tmp / fmt::format("cam{}.mp4", c + 1);
      if (!writers[static_cast<std::size_t>(c)].open(path.string(), cv::CAP_FFMPEG, fourcc, fps, cv::Size(cam.width, cam.height)))
        throw Error(fmt::format("{}: cannot open an MP4 writer (OpenCV's FFmpeg backend with 'mp4v')", path.string()));
      backgrounds.push_back(std::make_unique<Background>(options.background, cam, c));
      create_output_folder(tmp / "masks" / fmt::format("cam{}", c + 1));
      if (options.png) create_output_folder(tmp / fmt::format("cam{}", c + 1));
    }
    std::vector<std::int16_t> noise;   // grey levels, rounded
    if (options.noise > 0) {
      std::normal_distribution<double> normal(0.0, options.noise);
      noise.resize(kNoiseTable);
      for (auto& n : noise) n = static_cast<std::int16_t>(std::lround(std::clamp(normal(rng), -255.0, 255.0)));
    }

    std::vector<glm::vec3> vertices, blurred;
    std::vector<double> sub_frame;
    std::vector<cv::Mat> images(static_cast<std::size_t>(views)), masks(static_cast<std::size_t>(views)),
        accum(static_cast<std::size_t>(views)), scratch_mask(static_cast<std::size_t>(views));
    std::vector<std::size_t> noise_offset(static_cast<std::size_t>(views));
    const std::vector<int> png_params{cv::IMWRITE_PNG_COMPRESSION, 1};
    const auto start = std::chrono::steady_clock::now();
    for (int k = 0; k < truth.motion.frame_count; ++k) {
      const bool person = k >= first;
      for (auto& o : noise_offset) o = noise.empty() ? 0 : static_cast<std::size_t>(rng() % kNoiseTable);
      tbb::parallel_for(0, views, [&](int c) { backgrounds[static_cast<std::size_t>(c)]->next(images[static_cast<std::size_t>(c)]); });
      if (person && !options.blur) {
        skinned.pose(truth.motion.frame(k), vertices);
        renderer.update(vertices);
        tbb::parallel_for(0, views, [&](int c) {
          const auto i = static_cast<std::size_t>(c);
          renderer.render(cameras[i], images[i], masks[i]);
        });
      } else if (person) {
        // Sub-frame samples over half the frame interval; the mask is the mid-exposure one.
        for (int c = 0; c < views; ++c) accum[static_cast<std::size_t>(c)] = cv::Mat::zeros(images[static_cast<std::size_t>(c)].size(), CV_32FC3);
        for (int s = 0; s < kBlurSamples; ++s) {
          const double tau = 0.5 * ((s + 0.5) / kBlurSamples - 0.5);
          const int other = tau < 0 ? std::max(k - 1, first) : std::min(k + 1, truth.motion.frame_count - 1);
          interpolate(truth.skeleton, truth.motion.frame(k), truth.motion.frame(other), std::abs(tau), sub_frame);
          skinned.pose(sub_frame, vertices);
          renderer.update(vertices);
          tbb::parallel_for(0, views, [&](int c) {
            const auto i = static_cast<std::size_t>(c);
            cv::Mat img = images[i].clone();
            renderer.render(cameras[i], img, scratch_mask[i]);
            cv::accumulate(img, accum[i]);
          });
        }
        skinned.pose(truth.motion.frame(k), vertices);
        renderer.update(vertices);
        tbb::parallel_for(0, views, [&](int c) {
          const auto i = static_cast<std::size_t>(c);
          cv::Mat img = images[i].clone();
          renderer.render(cameras[i], img, masks[i]);
          accum[i].convertTo(images[i], CV_8UC3, 1.0 / kBlurSamples);
        });
      }
      tbb::parallel_for(0, views, [&](int c) {
        const auto i = static_cast<std::size_t>(c);
        cv::Mat& img = images[i];
        if (!person) masks[i] = cv::Mat::zeros(img.size(), CV_8U);
        if (!noise.empty()) {
          auto* p = img.ptr<std::uint8_t>(0);
          const std::size_t n = img.total() * 3;
          for (std::size_t j = 0; j < n; ++j)
            p[j] = static_cast<std::uint8_t>(std::clamp(p[j] + noise[(noise_offset[i] + j) & (kNoiseTable - 1)], 0, 255));
        }
        if (options.jpeg_quality > 0) {
          std::vector<std::uint8_t> jpeg;
          cv::imencode(".jpg", img, jpeg, {cv::IMWRITE_JPEG_QUALITY, options.jpeg_quality});
          img = cv::imdecode(jpeg, cv::IMREAD_COLOR);
        }
        writers[i].write(img);
        const std::string name = fmt::format("{:06d}.png", k);
        if (!cv::imwrite((tmp / "masks" / fmt::format("cam{}", c + 1) / name).string(), masks[i], png_params))
          throw Error(fmt::format("{}: cannot write the masks", tmp.string()));
        if (options.png && !cv::imwrite((tmp / fmt::format("cam{}", c + 1) / name).string(), img, png_params))
          throw Error(fmt::format("{}: cannot write the frames", tmp.string()));
      });
      TempFolder::throw_if_interrupted();
      if (progress) progress(k + 1, truth.motion.frame_count);
    }
    for (auto& w : writers) w.release();
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

    SynthSummary summary;
    summary.family = family;
    summary.frames = truth.motion.frame_count;
    summary.cameras = views;
    summary.width = cameras[0].width;
    summary.height = cameras[0].height;
    summary.fps_video = fps;
    summary.seconds = seconds;
    summary.frames_per_second = seconds > 0 ? summary.frames / seconds : 0.0;
    summary.codec = "mp4v";

    nlohmann::ordered_json shape_json = nlohmann::ordered_json::object();
    for (const auto& [name, w] : shape) shape_json[name] = w;
    const nlohmann::ordered_json subject{
        {"seed", options.seed},
        {"mesh", "MakeHuman base mesh, default rig and weights (CC0), data/mesh/makehuman"},
        {"family", family},
        {"shape", shape_json},
        {"girth_scale", skinned.girth_scale()},
        {"clothing",
         {{"shirt_pattern", clothing.shirt_pattern},
          {"trousers_pattern", clothing.trousers_pattern},
          {"short_sleeves", clothing.short_sleeves},
          {"period_m", clothing.period_m},
          {"shirt_rgb", {colour_json(clothing.shirt[0]), colour_json(clothing.shirt[1])}},
          {"trousers_rgb", {colour_json(clothing.trousers[0]), colour_json(clothing.trousers[1])}},
          {"skin_rgb", colour_json(clothing.skin)},
          {"shoes_rgb", colour_json(clothing.shoes)}}}};
    write_file_atomic(tmp / "subject.json", [&](std::ostream& s) { s << subject.dump(2) << '\n'; });
    // Timing stays out of summary.json so that the folder is byte-identical for a seed.
    const nlohmann::ordered_json summary_json{
        {"bvh", options.bvh.filename().string()},
        {"family", family},
        {"source_frames", {{"start", indices.front()}, {"stop", indices.back() + 1}, {"step", step}}},
        {"frames", summary.frames},
        {"empty_frames", options.empty_frames},
        {"cameras", views},
        {"width", summary.width},
        {"height", summary.height},
        {"fps", fps},
        {"codec", summary.codec},
        {"seed", options.seed},
        {"noise", options.noise},
        {"blur", options.blur},
        {"jpeg_quality", options.jpeg_quality},
        {"background", options.background},
        {"outputs", {"calib.yaml", "truth.bvh", "markers.jsonl", "subject.json", "cam<K>.mp4", "masks/cam<K>/NNNNNN.png"}}};
    write_file_atomic(tmp / "summary.json", [&](std::ostream& s) { s << summary_json.dump(2) << '\n'; });

    folder.commit();
    return summary;
  }
}

}  // namespace hypotrack
