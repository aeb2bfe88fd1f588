#pragma once
// The first pose and the person's skeleton found without keypoints, from each view's foreground
// alone (docs/init.md, "Without keypoints"):
//  1. where the person stands and how tall they are: the visual hull of the foregrounds (several
//     views: its floor point, vertical extent and principal horizontal axis) or the largest
//     foreground blob standing on the floor (one view); the template, standing there, measured
//     the same way from its own rendered silhouettes, gives the scale;
//  2. the template scaled uniformly by it (or a given skeleton as it is);
//  3. a pose library drawn from motion capture (init/pose_library.hpp) turned to yaw seeds about
//     the hull's axis and placed on the hull: every hypothesis scored in one batched call of the
//     likelihood's image cues (no appearance model yet, so no p_dynamic);
//  4. the best few, unlike one another, refined by the tracker's coarse-to-fine search; the best wins;
//  5. with the height unknown, that pose measured from its own silhouettes as the person was
//     (standing straight says little of a crouch or an arm above the head): the template
//     rescaled to match, and the pose refined once more.
#include <filesystem>
#include <span>

#include "hypotrack/init/initialise.hpp"
#include "hypotrack/likelihood/config.hpp"
#include "hypotrack/observe/view_observation.hpp"
#include "hypotrack/render/renderer.hpp"

namespace hypotrack {

// `cameras` (undistorted, at the observations' size: the observers' working cameras) and their
// `views` of one frame, the background already learned. `likelihood`: the tracker's; its
// p_dynamic is left out. `skeleton`: keep its lengths (null: the template, scaled); `body` its
// mapping file (empty: the family's built-in). Throws PersonNotSeen naming the views when the
// foregrounds show no person (none in a view, or an empty hull), Error for bad input.
InitResult initialise_from_silhouettes(Renderer& renderer, std::span<const Camera> cameras, std::span<const ViewObservation> views,
                                       const LikelihoodConfig& likelihood, const InitOptions& options,
                                       const BvhFile* skeleton = nullptr, const std::filesystem::path& body = {});

}  // namespace hypotrack
