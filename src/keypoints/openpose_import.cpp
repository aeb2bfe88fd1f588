#include "hypotrack/keypoints/openpose_import.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <system_error>

#include "hypotrack/util/error.hpp"
#include "hypotrack/util/limits.hpp"
#include "hypotrack/util/text_file.hpp"

namespace hypotrack {
namespace {

namespace fs = std::filesystem;

// The layouts' keypoint orders. COCO-18 and BODY_25: OpenPose's poseParameters.cpp
// (POSE_COCO_BODY_PARTS, POSE_BODY_25_BODY_PARTS). BODY_25B and HALPE_26: COCO-17's order, then
// their extra points, as Pose2Sim's skeletons.py numbers them.
constexpr std::array<std::string_view, 17> kCoco17 = {
    "Nose",      "LEye",      "REye",   "LEar",   "REar", "LShoulder", "RShoulder", "LElbow", "RElbow",
    "LWrist",    "RWrist",    "LHip",   "RHip",   "LKnee", "RKnee",    "LAnkle",    "RAnkle"};
constexpr std::array<std::string_view, 18> kCoco18 = {
    "Nose",  "Neck",  "RShoulder", "RElbow", "RWrist", "LShoulder", "LElbow", "LWrist", "RHip",
    "RKnee", "RAnkle", "LHip",     "LKnee",  "LAnkle", "REye",      "LEye",   "REar",   "LEar"};
constexpr std::array<std::string_view, 25> kBody25 = {
    "Nose",  "Neck",  "RShoulder", "RElbow", "RWrist", "LShoulder", "LElbow", "LWrist",    "MidHip",
    "RHip",  "RKnee", "RAnkle",    "LHip",   "LKnee",  "LAnkle",    "REye",   "LEye",      "REar",
    "LEar",  "LBigToe", "LSmallToe", "LHeel", "RBigToe", "RSmallToe", "RHeel"};
constexpr std::array<std::string_view, 25> kBody25B = {
    "Nose",   "LEye",   "REye",    "LEar",      "REar",  "LShoulder", "RShoulder", "LElbow",    "RElbow",
    "LWrist", "RWrist", "LHip",    "RHip",      "LKnee", "RKnee",     "LAnkle",    "RAnkle",    "Neck",
    "Head",   "LBigToe", "LSmallToe", "LHeel", "RBigToe", "RSmallToe", "RHeel"};
constexpr std::array<std::string_view, 26> kHalpe26 = {
    "Nose",   "LEye",   "REye",    "LEar",    "REar",      "LShoulder", "RShoulder", "LElbow", "RElbow",
    "LWrist", "RWrist", "LHip",    "RHip",    "LKnee",     "RKnee",     "LAnkle",    "RAnkle", "Head",
    "Neck",   "Hip",    "LBigToe", "RBigToe", "LSmallToe", "RSmallToe", "LHeel",     "RHeel"};

// Index in `names` of each COCO-17 keypoint (kCoco17 order, which is coco_keypoint_names' order).
std::array<int, kCocoKeypointCount> coco_indices(std::span<const std::string_view> names) {
  std::array<int, kCocoKeypointCount> out{};
  for (std::size_t k = 0; k < out.size(); ++k) {
    const auto it = std::find(names.begin(), names.end(), kCoco17[k]);
    out[k] = it == names.end() ? -1 : static_cast<int>(it - names.begin());
  }
  return out;
}

// Distance of keypoint `neck` from the midpoint of keypoints `a` and `b`, relative to |a − b|;
// negative when one of the three is missing or the shoulders coincide.
double neck_offset(const std::vector<float>& p, int neck, int a, int b) {
  const auto point = [&](int k) { return std::array<double, 3>{p[3 * k], p[3 * k + 1], p[3 * k + 2]}; };
  const auto n = point(neck), l = point(a), r = point(b);
  if (!(n[2] > 0 && l[2] > 0 && r[2] > 0)) return -1;
  const double width = std::hypot(l[0] - r[0], l[1] - r[1]);
  if (!(width > 0)) return -1;
  return std::hypot(n[0] - 0.5 * (l[0] + r[0]), n[1] - 0.5 * (l[1] + r[1])) / width;
}

// The frame number of a keypoint file name: the last digits of its stem, less "_keypoints".
int frame_of(const fs::path& file) {
  std::string stem = file.stem().string();
  constexpr std::string_view kSuffix = "_keypoints";
  if (stem.size() >= kSuffix.size() && stem.compare(stem.size() - kSuffix.size(), kSuffix.size(), kSuffix) == 0)
    stem.resize(stem.size() - kSuffix.size());
  std::size_t end = stem.size();
  while (end > 0 && !std::isdigit(static_cast<unsigned char>(stem[end - 1]))) --end;
  std::size_t begin = end;
  while (begin > 0 && std::isdigit(static_cast<unsigned char>(stem[begin - 1]))) --begin;
  if (begin == end) return -1;
  long long frame = 0;
  for (std::size_t i = begin; i < end; ++i) {
    frame = 10 * frame + (stem[i] - '0');
    if (frame >= kMaxFrames)
      throw Error(fmt::format("{}: frame number {}: more than the limit of {} (docs/limits.md)", file.string(),
                              stem.substr(begin, end - begin), kMaxFrames));
  }
  return static_cast<int>(frame);
}

std::vector<fs::path> sorted_entries(const fs::path& dir, bool folders) {
  std::vector<fs::path> out;
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const bool is_folder = it->is_directory(ec);
    if (folders ? is_folder : (!is_folder && it->path().extension() == ".json")) out.push_back(it->path());
  }
  if (ec) throw Error(fmt::format("{}: cannot be listed ({})", dir.string(), ec.message()));
  std::sort(out.begin(), out.end());
  return out;
}

// The view folders of a keypoint DIR, in view order (read_keypoints' rules).
std::vector<fs::path> view_folders(const fs::path& dir, int view_count) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw Error(fmt::format("{}: --keypoints: not a folder", dir.string()));
  if (fs::is_directory(dir / "cam1", ec)) {
    std::vector<fs::path> out;
    for (int v = 1; fs::is_directory(dir / fmt::format("cam{}", v), ec); ++v) out.push_back(dir / fmt::format("cam{}", v));
    return out;
  }
  const fs::path base = fs::is_directory(dir / "pose", ec) ? dir / "pose" : dir;
  std::vector<fs::path> folders = sorted_entries(base, true), pose2sim;
  std::copy_if(folders.begin(), folders.end(), std::back_inserter(pose2sim),
               [](const fs::path& p) { return p.filename().string().ends_with("_json"); });
  if (!pose2sim.empty()) return pose2sim;
  if (folders.empty() && view_count == 1 && !sorted_entries(base, false).empty()) return {base};
  return folders;
}

}  // namespace

std::string_view keypoint_layout_name(KeypointLayout layout) {
  switch (layout) {
    case KeypointLayout::Coco17: return "COCO-17";
    case KeypointLayout::Coco18: return "COCO-18";
    case KeypointLayout::Body25: return "BODY_25";
    case KeypointLayout::Body25B: return "BODY_25B";
    case KeypointLayout::Halpe26: return "HALPE_26";
  }
  return "";
}

std::span<const std::string_view> keypoint_layout_names(KeypointLayout layout) {
  switch (layout) {
    case KeypointLayout::Coco17: return kCoco17;
    case KeypointLayout::Coco18: return kCoco18;
    case KeypointLayout::Body25: return kBody25;
    case KeypointLayout::Body25B: return kBody25B;
    case KeypointLayout::Halpe26: return kHalpe26;
  }
  return {};
}

std::vector<std::vector<float>> parse_openpose_people(std::string_view text, const fs::path& name) {
  nlohmann::json doc;
  try {
    doc = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception&) {
    throw Error(fmt::format("{}: not JSON", name.string()));
  }
  if (!doc.is_object() || !doc.contains("people") || !doc["people"].is_array())
    throw Error(fmt::format("{}: no \"people\" array (not an OpenPose keypoint file)", name.string()));
  std::vector<std::vector<float>> people;
  for (std::size_t i = 0; i < doc["people"].size(); ++i) {
    const nlohmann::json& person = doc["people"][i];
    if (!person.is_object() || !person.contains("pose_keypoints_2d") || !person["pose_keypoints_2d"].is_array())
      throw Error(fmt::format("{}: people[{}] has no \"pose_keypoints_2d\" array", name.string(), i));
    const nlohmann::json& values = person["pose_keypoints_2d"];
    const std::size_t n = values.size();
    if (n != 3 * kCoco17.size() && n != 3 * kCoco18.size() && n != 3 * kBody25.size() && n != 3 * kHalpe26.size())
      throw Error(fmt::format("{}: people[{}] has {} values in pose_keypoints_2d, not x y c of 17 (COCO-17), 18 "
                              "(COCO-18), 25 (BODY_25, BODY_25B) or 26 (HALPE_26) keypoints",
                              name.string(), i, n));
    if (!people.empty() && n != people.front().size())
      throw Error(fmt::format("{}: people[{}] has {} values in pose_keypoints_2d, people[0] {}", name.string(), i, n,
                              people.front().size()));
    std::vector<float> p(n);
    for (std::size_t k = 0; k < n; ++k) {
      // Non-finite or beyond float: no image is 10^30 pixels wide.
      if (!values[k].is_number() || !(std::abs(values[k].get<double>()) < 1e30))
        throw Error(fmt::format("{}: people[{}].pose_keypoints_2d[{}] is {}, not a number within ±1e30", name.string(), i, k,
                                values[k].dump()));
      p[k] = values[k].get<float>();
    }
    people.push_back(std::move(p));
  }
  return people;
}

KeypointLayout detect_keypoint_layout(std::size_t values, std::span<const std::vector<float>> people) {
  switch (values / 3) {
    case 17: return KeypointLayout::Coco17;
    case 18: return KeypointLayout::Coco18;
    case 26: return KeypointLayout::Halpe26;
    default: break;
  }
  int body25 = 0, body25b = 0;
  for (const auto& p : people) {
    const double a = neck_offset(p, 1, 2, 5), b = neck_offset(p, 17, 5, 6);
    if (a < 0 || b < 0) continue;
    (a <= b ? body25 : body25b)++;
  }
  return body25b > body25 ? KeypointLayout::Body25B : KeypointLayout::Body25;
}

KeypointFrame to_coco17(std::span<const std::vector<float>> people, KeypointLayout layout) {
  const auto index = coco_indices(keypoint_layout_names(layout));
  KeypointFrame frame;
  for (const auto& p : people) {
    KeypointSet set{};
    for (std::size_t k = 0; k < set.size(); ++k) {
      const int i = index[k];
      if (i < 0 || !(p[3 * i + 2] > 0)) continue;
      set[k] = {p[3 * i], p[3 * i + 1], p[3 * i + 2]};
    }
    frame.people.push_back(set);
  }
  return frame;
}

KeypointFrame parse_openpose_json(std::string_view text, const fs::path& name) {
  const auto people = parse_openpose_people(text, name);
  return to_coco17(people, detect_keypoint_layout(people.empty() ? 0 : people.front().size(), people));
}

KeypointClip read_keypoints(const fs::path& dir, int view_count, int frames) {
  const std::vector<fs::path> folders = view_folders(dir, view_count);
  if (static_cast<int>(folders.size()) != view_count)
    throw Error(fmt::format("{}: --keypoints has {} view folder{} ({}), the calibration {} camera{}", dir.string(),
                            folders.size(), folders.size() == 1 ? "" : "s",
                            folders.empty() ? std::string("cam1, ... or Pose2Sim's pose/*_json expected")
                                            : fmt::format("{} first", folders.front().filename().string()),
                            view_count, view_count == 1 ? "" : "s"));
  // Each view's files by frame number.
  std::vector<std::map<int, fs::path>> files(folders.size());
  int available = -1, first = std::numeric_limits<int>::max();
  for (std::size_t v = 0; v < folders.size(); ++v) {
    for (const fs::path& file : sorted_entries(folders[v], false)) {
      const int f = frame_of(file);
      if (f < 0) throw Error(fmt::format("{}: no frame number in the file name", file.string()));
      if (const auto [it, fresh] = files[v].emplace(f, file); !fresh)
        throw Error(fmt::format("{}: frame {} again (also {})", file.string(), f, it->second.filename().string()));
    }
    if (files[v].empty()) throw Error(fmt::format("{}: no keypoint .json files", folders[v].string()));
    available = std::max(available, files[v].rbegin()->first + 1);
    first = std::min(first, files[v].begin()->first);
  }
  if (frames >= 0) first = 0;
  const int count = frames < 0 ? available - first : frames;
  // Every file's people first: a 75-value clip's layout is decided over all of them.
  std::vector<std::vector<std::vector<std::vector<float>>>> raw(folders.size());
  std::vector<std::vector<float>> all;
  std::size_t values = 0;
  fs::path first_file;
  for (std::size_t v = 0; v < folders.size(); ++v) {
    raw[v].resize(static_cast<std::size_t>(count));
    for (int k = 0; k < count; ++k) {
      const int f = first + k;
      const auto it = files[v].find(f);
      if (it == files[v].end())
        throw Error(fmt::format("{}: no keypoints of frame {} (its files hold frames {} to {}; {} to {} needed)",
                                folders[v].string(), f, files[v].begin()->first, files[v].rbegin()->first, first,
                                first + count - 1));
      auto people = parse_openpose_people(read_text_file(it->second, text_kind::kKeypoints), it->second);
      if (!people.empty()) {
        if (values == 0) values = people.front().size(), first_file = it->second;
        if (people.front().size() != values)
          throw Error(fmt::format("{}: {} values per person, {} {}", it->second.string(), people.front().size(),
                                  first_file.filename().string(), values));
        all.insert(all.end(), people.begin(), people.end());
      }
      raw[v][static_cast<std::size_t>(k)] = std::move(people);
    }
  }
  const KeypointLayout layout = detect_keypoint_layout(values, all);
  KeypointClip clip;
  clip.first_frame = first;
  clip.views.resize(folders.size());
  for (std::size_t v = 0; v < folders.size(); ++v)
    for (const auto& people : raw[v]) clip.views[v].push_back(to_coco17(people, layout));
  return clip;
}

}  // namespace hypotrack
