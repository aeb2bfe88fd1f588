#pragma once
// Accuracy without ground truth from 2D keypoints: a tracked model's COCO keypoints projected
// into a camera against that camera's detections (OpenPose JSON, keypoints/openpose_import.hpp).
// Tracked without camera K and projected into K, it measures the track against a view it never
// saw (leave-one-camera-out; docs/keypoints.md, "reproject").
#include <filesystem>
#include <string>
#include <vector>

#include "hypotrack/keypoints/keypoints.hpp"

namespace hypotrack {

struct KeypointErrorStats {
  int count = 0;                    // detections compared
  double median_pct = 0, p90_pct = 0;   // of the person's image height; 0 when count is 0
};

struct CameraReprojection {
  std::string name;                 // the calibration's camera
  int view = 0;                     // its 1-based number, the keypoint folder it reads
  int frames = 0;                   // frames with a person compared
  std::vector<KeypointErrorStats> keypoints;   // COCO-17 order
  KeypointErrorStats all;
};

struct ReprojectReport {
  std::vector<CameraReprojection> cameras;
  KeypointErrorStats all;           // over every camera
  double min_confidence = 0.3;
};

// Per tracked frame (frames.jsonl's video frames that the keypoints also hold) and camera: the
// track's model keypoints (default_keypoint_model at the track's first frame, fixed to the
// tracked body's parts; the body as silhouette-iou takes it) projected with lens distortion;
// the detected person whose confident keypoints lie nearest them (median distance); each of
// that person's keypoints of confidence ≥ min_confidence compared: the pixel distance over the
// person's image height, the projected model's extent in image rows from its head top (HumanEva
// marker) to the lower ankle. Frames where the model is behind the camera or under 8 pixels tall
// are left out. `cameras`: names or 1-based numbers (empty: every camera of `calib`). Errors
// name the file: no frame in common, no detection compared.
ReprojectReport reproject_keypoints(const std::filesystem::path& track_dir, const std::filesystem::path& keypoints_dir,
                                    const std::filesystem::path& calib, const std::vector<std::string>& cameras,
                                    double min_confidence = 0.3);

}  // namespace hypotrack
