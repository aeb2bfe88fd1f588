#pragma once
// Reading OpenPose-format keypoint JSON, whoever wrote it (hypotrack's `keypoints`, OpenPose's
// --write_json, Pose2Sim): the body layout is told from the number of values per person and
// mapped onto COCO-17 by keypoint name (docs/keypoints.md, "Formats").
#include <filesystem>
#include <span>
#include <string_view>
#include <vector>

#include "hypotrack/keypoints/keypoints.hpp"

namespace hypotrack {

// The body layouts of pose_keypoints_2d. Body25 and Body25B both hold 25 keypoints.
enum class KeypointLayout { Coco17, Coco18, Body25, Body25B, Halpe26 };

// "COCO-17", "COCO-18", "BODY_25", "BODY_25B", "HALPE_26".
std::string_view keypoint_layout_name(KeypointLayout layout);
// The keypoint names of a layout, in its order (OpenPose's names: "Nose", "LShoulder", ...).
std::span<const std::string_view> keypoint_layout_names(KeypointLayout layout);

// One file's people as the file gives them: pose_keypoints_2d of each, x y c per keypoint.
// Throws Error("<name>: ...") for text that is not such a file, a value count that is not 3×17,
// 3×18, 3×25 or 3×26, people of different counts, or a value that is not a finite number.
std::vector<std::vector<float>> parse_openpose_people(std::string_view text, const std::filesystem::path& name);

// The layout of people of `values` values each; for 75 values (BODY_25 or BODY_25B) the people
// decide: in BODY_25 keypoint 1 is the neck, between the shoulders 2 and 5; in BODY_25B keypoint
// 17 is, between 5 and 6. Whichever neck lies nearer its shoulders' midpoint in more people wins,
// BODY_25 (OpenPose's default) when no person has those three keypoints.
KeypointLayout detect_keypoint_layout(std::size_t values, std::span<const std::vector<float>> people);

// People of `layout` in COCO-17 order; a keypoint of confidence 0, or one the layout lacks, is
// missing (confidence 0).
KeypointFrame to_coco17(std::span<const std::vector<float>> people, KeypointLayout layout);

// One JSON file as COCO-17 (parse, detect, map).
KeypointFrame parse_openpose_json(std::string_view text, const std::filesystem::path& name);

// A clip's keypoints: `view_count` folders of per-frame JSON files, views[v][f] the file of video
// frame f (0 ≤ f < frames; frames < 0: every frame from the earliest any folder holds, which
// becomes the clip's first_frame, to the last; a folder lacking a frame between is an error). The folders
// are, in this order of preference: DIR/cam<K> (K = 1..view_count; hypotrack's `keypoints`),
// DIR/pose/*_json or DIR/*_json (Pose2Sim), else DIR's sub-folders, sorted by name; a DIR of
// JSON files and no folder is one view. A file's frame is the last number in its name before
// ".json" and an optional "_keypoints" (000012_keypoints.json, cam01_000012.json,
// video_000000000012_keypoints.json). The layout is decided once for the clip. Throws Error
// naming the folder or file: a folder count other than view_count, a missing frame, a file
// that does not parse.
KeypointClip read_keypoints(const std::filesystem::path& dir, int view_count, int frames);

}  // namespace hypotrack
