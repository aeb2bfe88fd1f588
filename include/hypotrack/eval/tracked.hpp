#pragma once
// What the measures without ground truth (silhouette-iou, reproject) read of a `hypotrack track`
// output folder: how it tracked (summary.json), the body it scored with, its frame numbers.
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "hypotrack/model/body_model.hpp"

namespace hypotrack {

// What a track's summary.json says about how it tracked: the cameras (track --cameras; empty: all
// the calibration's), the body mapping file (track --body; empty: the built-in one) and the
// fitted shape per part name (track --fit-shape; null without). A folder without summary.json
// gives none of them.
struct TrackedSetup {
  std::vector<std::string> cameras;
  std::filesystem::path body;
  nlohmann::json shape;
};
TrackedSetup tracked_setup(const std::filesystem::path& summary_json);

// The body the track scored with: the mapping with the fitted shape applied, part by part.
BodyModel tracked_body(const Skeleton& skeleton, const std::filesystem::path& mapping, const nlohmann::json& shape,
                       const std::filesystem::path& summary_json);

// The video frame numbers of a track's frames.jsonl, increasing (motion.bvh's frame k is the k-th).
std::vector<int> tracked_frames(const std::filesystem::path& jsonl);

}  // namespace hypotrack
