#pragma once
// A small synthetic multi-view sequence for the tracker tests: the committed CMU walk rendered with
// the Embree renderer (labels, clothing colours, textured background, noise; likelihood/synthetic),
// written as cam<K>.mp4 with a calib.yaml and the true motion as truth.bvh. The videos open with
// empty frames, so the median background of the clip is the empty scene; the tracked frames follow.
#include <gtest/gtest.h>

#include <filesystem>
#include <fmt/format.h>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/videoio.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "hypotrack/io/bvh.hpp"
#include "hypotrack/io/calibration.hpp"
#include "hypotrack/likelihood/synthetic.hpp"
#include "hypotrack/model/body_model.hpp"
#include "hypotrack/render/framing.hpp"
#include "hypotrack/batch/track_runner.hpp"
#include "hypotrack/track/track_output.hpp"
#include "hypotrack/track/tracker.hpp"

namespace hypotrack::track_test {

// `track`'s run of one sequence (batch/track_runner.hpp).
using batch::run_track;
using batch::TrackJob;

struct SyntheticSequence {
  std::filesystem::path dir;
  std::vector<std::filesystem::path> videos;
  std::filesystem::path calib, truth;
  int empty_frames = 0;   // the tracked frames are [empty_frames, empty_frames + frames)
  int frames = 0;
};

// `frames` frames of the walk from `first`, every `step`, seen by `views` cameras around the
// walker at `width` × `height`.
inline SyntheticSequence make_synthetic_sequence(const std::filesystem::path& dir, int views = 2, int frames = 5,
                                                 int width = 160, int height = 120, int first = 700, int step = 4,
                                                 int empty_frames = 8) {
  std::filesystem::create_directories(dir);
  const BvhFile walk = read_bvh(std::filesystem::path(HYPOTRACK_DATA_DIR) / "mocap" / "cmu_131_01_start_walk_stop.bvh");
  const BodyModel body = build_body_model(walk.skeleton);
  const BvhFile truth = select_frames(walk, first, first + (frames - 1) * step, step, "walk");
  const int middle = frames / 2;
  std::vector<Camera> cameras;
  for (int v = 0; v < views; ++v) {
    Camera c = front_camera(walk.skeleton, body, truth.motion.frame(middle), width, height, 0.7, 4.0, 0.4 + v * 1.5708);
    c.name = fmt::format("cam{}", v + 1);
    cameras.push_back(c);
  }
  RendererOptions ro;
  ro.backend = "embree";
  const auto renderer = make_renderer(ro);
  SyntheticSequence seq;
  seq.dir = dir;
  seq.calib = dir / "calib.yaml";
  seq.truth = dir / "truth.bvh";
  seq.empty_frames = empty_frames;
  seq.frames = frames;
  write_calibration(seq.calib, cameras);
  write_bvh(seq.truth, truth);
  std::vector<cv::VideoWriter> writers;
  for (int v = 0; v < views; ++v) {
    seq.videos.push_back(dir / fmt::format("cam{}.mp4", v + 1));
    writers.emplace_back(seq.videos.back().string(), cv::VideoWriter::fourcc('m', 'p', '4', 'v'), 30.0,
                         cv::Size(width, height));
    EXPECT_TRUE(writers.back().isOpened()) << seq.videos.back();
  }
  SyntheticOptions so;
  for (int f = 0; f < frames; ++f) {
    const SyntheticFrames s = render_synthetic_frames(*renderer, walk.skeleton, body, truth.motion.frame(f), cameras, so);
    if (f == 0)
      for (int k = 0; k < empty_frames; ++k)
        for (int v = 0; v < views; ++v) writers[v].write(s.empty_frames[v][static_cast<std::size_t>(k) % s.empty_frames[v].size()]);
    for (int v = 0; v < views; ++v) writers[v].write(s.images[v]);
  }
  return seq;
}

// A `track` job over the whole sequence from its true first pose into `out`, quiet, without
// overlays; tests set what they vary (backend, scale, validation, ...).
inline TrackJob sequence_job(const SyntheticSequence& seq, const std::filesystem::path& out, const std::string& backend = "embree") {
  TrackJob j;
  j.videos = seq.videos;
  j.calib = seq.calib;
  j.init = initial_pose_from_bvh(seq.truth.string() + ":0");
  j.frames = {seq.empty_frames, seq.empty_frames + seq.frames, 1};
  j.out = out;
  j.options.backend = backend;
  j.options.empty_frames = seq.empty_frames;
  j.overlays = false;
  j.keypoints = "none";   // the image cues alone; the keypoint cue has its own tests
  j.progress = false;
  return j;
}

inline std::vector<nlohmann::json> read_jsonl(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::vector<nlohmann::json> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(nlohmann::json::parse(line));
  return lines;
}

inline std::vector<glm::dvec3> markers_of(const nlohmann::json& line) {
  std::vector<glm::dvec3> out;
  for (std::string_view name : humaneva_marker_names()) {
    const auto& m = line.at("markers").at(std::string(name));
    out.emplace_back(m[0].get<double>(), m[1].get<double>(), m[2].get<double>());
  }
  return out;
}

// MPJPE (mm) per tracked frame of a frames.jsonl against the truth BVH (frame k of the file for line k).
inline std::vector<double> errors_mm(const std::filesystem::path& jsonl, const std::filesystem::path& truth_bvh) {
  const BvhFile truth = read_bvh(truth_bvh);
  const BodyModel body = build_body_model(truth.skeleton);
  std::vector<double> out;
  const auto lines = read_jsonl(jsonl);
  for (std::size_t k = 0; k < lines.size(); ++k) {
    const auto est = markers_of(lines[k]);
    const auto ref = humaneva_markers(truth.skeleton, body, truth.motion.frame(static_cast<int>(k)));
    out.push_back(mpjpe_mm(est, ref));
  }
  return out;
}

}  // namespace hypotrack::track_test
