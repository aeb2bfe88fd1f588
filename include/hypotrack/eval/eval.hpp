#pragma once
// Accuracy against ground truth on the 15 HumanEva markers (model/body_model.hpp): MPJPE,
// root-aligned MPJPE (the estimate's pelvis moved onto the truth's), PA-MPJPE (after a per-frame
// similarity Procrustes alignment), PCK at 50 mm, and the pelvis error split along and across a
// camera's line of sight.
#include <filesystem>
#include <glm/glm.hpp>
#include <string>
#include <vector>

#include "hypotrack/io/bvh.hpp"

namespace hypotrack {

// Marker positions per frame, metres, world Y up, in humaneva_marker_names() order.
struct MarkerSequence {
  std::string source;                         // the file read, for messages
  std::vector<int> frames;                    // video frame numbers, increasing
  std::vector<std::vector<glm::dvec3>> markers;
};

// Reads the lines {"frame": k, "markers": {"pelvis": [x, y, z], ...}} of a .jsonl file, or of a
// folder's markers.jsonl (synth) or frames.jsonl (track; lines without "markers" are an error).
// Every line must carry all 15 markers; frames must increase. Errors name the file and line.
// A .trc (io/trc.hpp) gives its markers of those 15 names (any others are ignored; mm and cm
// converted), its Frame# the frame numbers; a .bvh, bvh_marker_sequence of it.
MarkerSequence read_marker_sequence(const std::filesystem::path& file_or_dir);

// The markers of a track's frames.jsonl (or synth's markers.jsonl) as a TRC in metres (track's
// markers.trc): Frame# the video frame, Time frame / video_fps, DataRate `rate`. Read a line at a
// time, so memory does not grow with the sequence.
void write_markers_trc(const std::filesystem::path& records, const std::filesystem::path& trc, double rate, double video_fps);

// The markers of every frame of a BVH, from the built-in body model of its skeleton family.
MarkerSequence bvh_marker_sequence(const BvhFile& bvh, const std::string& source);

// Throws Error when the two BVHs do not share a skeleton (joint names and parents) or units.
void check_same_skeleton(const BvhFile& truth, const BvhFile& estimate, const std::string& truth_name,
                         const std::string& estimate_name);

struct EvalResult {
  std::vector<int> frames;
  double mpjpe_mm = 0, pa_mpjpe_mm = 0;
  double root_aligned_mpjpe_mm = 0;           // each frame's estimate translated so its pelvis is the truth's
  double pck_50mm = 0;                        // fraction of marker errors below 50 mm
  std::vector<double> per_joint_mm;           // 15, mean over frames
  std::vector<double> per_frame_mm;           // mean over markers
  std::vector<double> per_frame_pa_mm;
  std::vector<double> per_frame_root_aligned_mm;
  std::vector<std::vector<double>> errors_mm; // [frame][marker]
};

// The estimate must hold exactly the truth's frames, in metres like the truth (a pelvis-to-neck
// distance off by more than ×2 is a unit mismatch); each is a one-line Error otherwise.
EvalResult evaluate(const MarkerSequence& truth, const MarkerSequence& estimate);

// The pelvis error of each frame split along the ray from a camera's centre through the true pelvis
// (signed: + is farther from the camera) and across it, mm. From one view the silhouette's scale is
// all that tells depth along that ray, so a monocular track's error shows there first. Frames as
// evaluate() checks them.
struct RaySplit {
  std::vector<double> along_mm, across_mm;     // per frame
  double mean_along_mm = 0, mean_abs_along_mm = 0, mean_across_mm = 0;
};
RaySplit pelvis_ray_split(const MarkerSequence& truth, const MarkerSequence& estimate, const glm::dvec3& camera_centre);

// The similarity transform (scale, rotation, translation) of `from` best fitting `to` in least
// squares (Umeyama), applied to `from`.
std::vector<glm::dvec3> procrustes_align(const std::vector<glm::dvec3>& from, const std::vector<glm::dvec3>& to);

}  // namespace hypotrack
