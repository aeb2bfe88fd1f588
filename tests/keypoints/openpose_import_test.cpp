// Reading OpenPose-format keypoints: real Pose2Sim files (BODY_25B, two people), the same people
// rewritten in the other layouts (COCO-17, COCO-18, BODY_25, HALPE_26) and folder namings, and
// the bad inputs, each a one-line Error naming the file.
#include "hypotrack/keypoints/openpose_import.hpp"

#include <gtest/gtest.h>

#include "error_of.hpp"
#include <unistd.h>

#include <fmt/format.h>

#include <fstream>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>

#include "hypotrack/util/error.hpp"

namespace hypotrack {
namespace {

namespace fs = std::filesystem;
const fs::path kTrial = fs::path(HYPOTRACK_DATA_DIR) / "keypoints" / "pose2sim_balancing";

fs::path fresh_dir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("hypotrack_import_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::string slurp(const fs::path& file) {
  std::ifstream in(file);
  return {std::istreambuf_iterator<char>(in), {}};
}

void write(const fs::path& file, const std::string& text) {
  fs::create_directories(file.parent_path());
  std::ofstream(file) << text;
}

// A person's keypoints by name (x y c), from values in `from` order.
std::map<std::string, std::array<float, 3>> by_name(const std::vector<float>& values, KeypointLayout from) {
  std::map<std::string, std::array<float, 3>> out;
  const auto names = keypoint_layout_names(from);
  for (std::size_t k = 0; k < names.size(); ++k) out[std::string(names[k])] = {values[3 * k], values[3 * k + 1], values[3 * k + 2]};
  return out;
}

// The same person in `to` order; a keypoint `from` lacks is the mean of `fill`'s two (the neck
// and the mid-hip, as OpenPose places them), or missing.
std::vector<float> relayout(const std::vector<float>& values, KeypointLayout from, KeypointLayout to) {
  auto named = by_name(values, from);
  const auto mean = [&](const char* a, const char* b) {
    const auto p = named.at(a), q = named.at(b);
    return std::array<float, 3>{0.5f * (p[0] + q[0]), 0.5f * (p[1] + q[1]), std::min(p[2], q[2])};
  };
  if (!named.count("Neck")) named["Neck"] = mean("LShoulder", "RShoulder");
  named["MidHip"] = mean("LHip", "RHip");
  std::vector<float> out;
  for (const auto name : keypoint_layout_names(to)) {
    const auto it = named.find(std::string(name));
    const std::array<float, 3> v = it == named.end() ? std::array<float, 3>{0, 0, 0} : it->second;
    out.insert(out.end(), v.begin(), v.end());
  }
  return out;
}

std::string openpose_text(const std::vector<std::vector<float>>& people) {
  nlohmann::json doc{{"version", 1.3}, {"people", nlohmann::json::array()}};
  for (const auto& p : people) doc["people"].push_back({{"person_id", {-1}}, {"pose_keypoints_2d", p}});
  return doc.dump();
}

void expect_same(const KeypointFrame& a, const KeypointFrame& b) {
  ASSERT_EQ(a.people.size(), b.people.size());
  for (std::size_t p = 0; p < a.people.size(); ++p)
    for (std::size_t k = 0; k < kCocoKeypointCount; ++k) {
      EXPECT_FLOAT_EQ(a.people[p][k].x, b.people[p][k].x) << p << " " << k;
      EXPECT_FLOAT_EQ(a.people[p][k].y, b.people[p][k].y) << p << " " << k;
      EXPECT_FLOAT_EQ(a.people[p][k].confidence, b.people[p][k].confidence) << p << " " << k;
    }
}

TEST(OpenPoseImport, ReadsPose2SimsRealBody25BProject) {
  // The trial folder: its pose/cam0K_json folders are the views, in order.
  const KeypointClip clip = read_keypoints(kTrial, 4, 3);
  ASSERT_EQ(clip.view_count(), 4);
  for (const auto& view : clip.views) ASSERT_EQ(view.size(), 3u);
  const KeypointFrame& f = clip.views[0][0];
  ASSERT_EQ(f.people.size(), 2u);   // the athlete and a person in the background
  const KeypointSet& athlete = f.people[0];
  // cam01.0000.json's values, BODY_25B: 0 nose, 1 left eye, 6 right shoulder, 15 left ankle.
  EXPECT_FLOAT_EQ(athlete[coco_keypoint_index("nose")].x, 505.232f);
  EXPECT_FLOAT_EQ(athlete[coco_keypoint_index("nose")].y, 431.63f);
  EXPECT_FLOAT_EQ(athlete[coco_keypoint_index("left_eye")].x, 515.849f);
  EXPECT_FLOAT_EQ(athlete[coco_keypoint_index("right_shoulder")].x, 384.303f);
  EXPECT_FLOAT_EQ(athlete[coco_keypoint_index("left_ankle")].y, 1078.38f);
  EXPECT_FLOAT_EQ(athlete[coco_keypoint_index("right_ankle")].confidence, 0.658113f);
  // The bystander's right shoulder is 0, 0, 0 in the file: missing.
  EXPECT_EQ(f.people[1][coco_keypoint_index("right_shoulder")].confidence, 0.0f);
  // The pose folder itself works too, and the layout is BODY_25B, not BODY_25.
  expect_same(read_keypoints(kTrial / "pose", 4, 1).views[3][0], clip.views[3][0]);
  const auto people = parse_openpose_people(slurp(kTrial / "pose/cam02_json/cam02.0001.json"), "cam02.0001.json");
  EXPECT_EQ(detect_keypoint_layout(75, people), KeypointLayout::Body25B);
}

// Every layout, written from the real people, reads back as the same COCO-17 keypoints; each
// folder naming (hypotrack's, OpenPose's --write_json, Pose2Sim's) finds the frames.
TEST(OpenPoseImport, EveryLayoutAndNamingGivesTheSameKeypoints) {
  const fs::path dir = fresh_dir("layouts");
  std::vector<std::vector<std::vector<float>>> frames;   // [frame][person] BODY_25B values of cam01
  for (int f = 0; f < 3; ++f)
    frames.push_back(parse_openpose_people(slurp(kTrial / fmt::format("pose/cam01_json/cam01.{:04}.json", f)), "x"));
  const KeypointClip real = read_keypoints(kTrial, 4, 3);
  for (const KeypointLayout layout :
       {KeypointLayout::Coco17, KeypointLayout::Coco18, KeypointLayout::Body25, KeypointLayout::Halpe26}) {
    const std::string name(keypoint_layout_name(layout));
    const auto file = [&](int f) {
      switch (layout) {
        case KeypointLayout::Coco17: return dir / name / fmt::format("cam1/{:06}_keypoints.json", f);
        case KeypointLayout::Body25: return dir / name / fmt::format("video/video_{:012}_keypoints.json", f);
        default: return dir / name / "pose" / fmt::format("cam01_json/cam01_{:06}.json", f);
      }
    };
    for (int f = 0; f < 3; ++f) {
      std::vector<std::vector<float>> people;
      for (const auto& p : frames[static_cast<std::size_t>(f)]) people.push_back(relayout(p, KeypointLayout::Body25B, layout));
      write(file(f), openpose_text(people));
      EXPECT_EQ(detect_keypoint_layout(people.front().size(), people), layout) << name;
    }
    const KeypointClip clip = read_keypoints(dir / name, 1, -1);
    ASSERT_EQ(clip.views.front().size(), 3u) << name;
    for (int f = 0; f < 3; ++f) expect_same(clip.views[0][static_cast<std::size_t>(f)], real.views[0][static_cast<std::size_t>(f)]);
  }
}

TEST(OpenPoseImport, HypotracksOwnFilesRoundTrip) {
  const fs::path dir = fresh_dir("own");
  const KeypointClip real = read_keypoints(kTrial, 4, 3);
  for (int v = 0; v < 4; ++v) {
    fs::create_directories(openpose_json_path(dir, v + 1, 0).parent_path());
    for (int f = 0; f < 3; ++f)
      write_openpose_json(openpose_json_path(dir, v + 1, f), real.views[static_cast<std::size_t>(v)][static_cast<std::size_t>(f)].people);
  }
  write_openpose_json(openpose_json_path(dir, 1, 3), {});   // a frame without people
  // Views 2-4 stop at frame 2: all frames of a clip need every view.
  EXPECT_THROW(read_keypoints(dir, 4, -1), Error);
  const KeypointClip clip = read_keypoints(dir, 4, 3);
  for (int v = 0; v < 4; ++v)
    for (int f = 0; f < 3; ++f)
      expect_same(clip.views[static_cast<std::size_t>(v)][static_cast<std::size_t>(f)],
                  real.views[static_cast<std::size_t>(v)][static_cast<std::size_t>(f)]);
}

TEST(OpenPoseImport, BadFilesAreOneLineErrorsNamingTheFile) {
  const auto parse = [](const std::string& text) { return error_of([&] { parse_openpose_json(text, "f.json"); }); };
  EXPECT_EQ(parse("{\"people\": [}"), "f.json: not JSON");
  EXPECT_EQ(parse("[1, 2]"), "f.json: no \"people\" array (not an OpenPose keypoint file)");
  EXPECT_EQ(parse("{\"people\": [{\"face_keypoints_2d\": []}]}"), "f.json: people[0] has no \"pose_keypoints_2d\" array");
  EXPECT_EQ(parse(openpose_text({std::vector<float>(60, 1.0f)})),
            "f.json: people[0] has 60 values in pose_keypoints_2d, not x y c of 17 (COCO-17), 18 (COCO-18), 25 (BODY_25, "
            "BODY_25B) or 26 (HALPE_26) keypoints");
  EXPECT_EQ(parse(openpose_text({std::vector<float>(51, 1.0f), std::vector<float>(54, 1.0f)})),
            "f.json: people[1] has 54 values in pose_keypoints_2d, people[0] 51");
  std::string text = openpose_text({std::vector<float>(51, 1.0f)});
  text.replace(text.find("1.0"), 3, "1e31");
  EXPECT_EQ(parse(text), "f.json: people[0].pose_keypoints_2d[0] is 1e+31, not a number within ±1e30");
  text.replace(text.find("1e31"), 4, "1e999");   // beyond a double: not JSON to nlohmann, as NaN is
  EXPECT_EQ(parse(text), "f.json: not JSON");
  text = openpose_text({std::vector<float>(51, 1.0f)});
  text.replace(text.find("1.0"), 3, "\"a\"");
  EXPECT_EQ(parse(text), "f.json: people[0].pose_keypoints_2d[0] is \"a\", not a number within ±1e30");
  EXPECT_TRUE(parse_openpose_json("{\"people\": []}", "f.json").people.empty());

  const fs::path dir = fresh_dir("bad");
  EXPECT_EQ(error_of([&] { read_keypoints(kTrial, 2, 3); }),
            kTrial.string() + ": --keypoints has 4 view folders (cam01_json first), the calibration 2 cameras");
  EXPECT_EQ(error_of([&] { read_keypoints(kTrial, 4, 5); }),
            (kTrial / "pose" / "cam01_json").string() + ": no keypoints of frame 3 (its files hold frames 0 to 2; 0 to 4 needed)");
  EXPECT_EQ(error_of([&] { read_keypoints(dir / "none", 1, 1); }), (dir / "none").string() + ": --keypoints: not a folder");
  write(dir / "a" / "cam1" / "000000_keypoints.json", openpose_text({std::vector<float>(51, 1.0f)}));
  write(dir / "a" / "cam1" / "000001_keypoints.json", openpose_text({std::vector<float>(54, 1.0f)}));
  EXPECT_EQ(error_of([&] { read_keypoints(dir / "a", 1, 2); }),
            (dir / "a" / "cam1" / "000001_keypoints.json").string() + ": 54 values per person, 000000_keypoints.json 51");
  write(dir / "a" / "cam1" / "000001_keypoints.json", "{\"people\": ");
  EXPECT_EQ(error_of([&] { read_keypoints(dir / "a", 1, 2); }), (dir / "a" / "cam1" / "000001_keypoints.json").string() + ": not JSON");
  write(dir / "a" / "cam1" / "1.json", "{\"people\": []}");
  EXPECT_EQ(error_of([&] { read_keypoints(dir / "a", 1, 2); }),
            (dir / "a" / "cam1" / "1.json").string() + ": frame 1 again (also 000001_keypoints.json)");
  write(dir / "b" / "cam1" / "pose.json", "{\"people\": []}");
  EXPECT_EQ(error_of([&] { read_keypoints(dir / "b", 1, 1); }), (dir / "b" / "cam1" / "pose.json").string() + ": no frame number in the file name");
}

}  // namespace
}  // namespace hypotrack
