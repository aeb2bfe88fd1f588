#pragma once
// The SequenceRunner `hypotrack batch` uses until the tracker (issue 11) is wired in. It does
// the observation stage of every frame for real, and nothing it does not do is claimed: each
// view's frame is decoded, undistorted with its calibrated camera and turned into the
// colour-bin image (observe/colour_bins.hpp); the init pose and skeleton are read and checked.
// Track options are part of the fingerprint but otherwise unused: there is no tracker yet.
// Outputs in spec.out_dir:
//   observations.jsonl      one line per frame: per view the occupied colour bins, the most
//                           frequent bin, and the SHA-256 of the bin image
//   colour_histograms.json  each view's colour histogram summed over the tracked frames
// Checkpoint state: the summed histograms and the frame count.
#include <optional>

#include "hypotrack/batch/sequence_runner.hpp"

namespace hypotrack::batch {

inline constexpr const char* k_observation_runner_id = "observation-v1";

SequenceOutcome run_observation(const SequenceSpec& spec, const std::optional<Checkpoint>& resume, CheckpointSink& sink);

}  // namespace hypotrack::batch
