#pragma once
// `hypotrack synth`: calibrated multi-view video of the MakeHuman mesh driven by a BVH, with the
// ground truth beside it (docs/synth.md lists the output folder).
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "hypotrack/model/camera.hpp"
#include "hypotrack/synth/human_mesh.hpp"
#include "hypotrack/synth/mesh_renderer.hpp"
#include "hypotrack/synth/retarget.hpp"

namespace hypotrack {

// The largest side of a view: MPEG-4 Part 2 ('mp4v') stores each side in 13 bits, and FFmpeg's
// encoder refuses 8192.
constexpr int kMaxSynthSide = 8191;

struct SynthOptions {
  std::filesystem::path bvh;
  std::filesystem::path out;
  std::string frames = "0:";              // A:B[:STEP], half-open
  int cameras = 4;                        // placed around the subject (ignored with calib)
  std::filesystem::path calib;            // views of an existing calibration instead
  int width = 640, height = 480;          // ignored with calib (its sizes are used)
  std::string background = "#707070";     // "#rrggbb", or a video or image file
  std::uint64_t seed = 1;
  double noise = 0.0;                     // sensor noise σ in 8-bit grey levels
  bool blur = false;                      // motion blur from 3 sub-frame samples
  int jpeg_quality = 0;                   // 1..100: each frame goes through JPEG first, as a camera's; 0: off
  int empty_frames = 0;                   // leading frames without the person
  std::string shape;                      // "target=w,..." morph weights; empty: chosen by seed
  bool png = false;                       // also cam<K>/NNNNNN.png
  bool force = false;                     // replace an earlier synth output at `out`
  std::filesystem::path mesh_dir;         // empty: data_dir()/mesh/makehuman
  std::filesystem::path retarget;         // empty: data_dir()/synth/retarget.yaml

  void validate() const;                  // throws Error naming the bad field
};

struct SynthSummary {
  std::string family;
  int frames = 0;            // video frames per camera (empty ones included)
  int cameras = 0;
  int width = 0, height = 0;
  double fps_video = 0.0;    // the videos' frame rate (the BVH's, over STEP)
  double seconds = 0.0;      // wall time of the render loop
  double frames_per_second = 0.0;   // video frames (all cameras) rendered per second
  std::string codec;
};

// Placed cameras: `count` views on a circle around `centre`, at eye height, framing a figure
// moving within `radius` metres of it.
std::vector<Camera> place_cameras(int count, int width, int height, const glm::dvec3& centre, double radius);

// Which garment covers each triangle, from the dominant rig bone of its first vertex.
std::vector<Garment> garments(const HumanMesh& mesh, bool short_sleeves);

// Writes the whole output folder (through a temporary folder renamed at the end); `progress`
// gets (frames done, frames total).
SynthSummary run_synth(const SynthOptions& options, const std::function<void(int, int)>& progress = {});

}  // namespace hypotrack
