#pragma once
// Default cameras that frame a posed body (used without a calibration: `hypotrack render`,
// benchmarks, tests).
#include <span>

#include "hypotrack/model/body_model.hpp"
#include "hypotrack/model/camera.hpp"

namespace hypotrack {

// A perspective camera `distance_m` from the centre of the body's bounding box, on the side its
// hips face (+z when that is undefined) turned by `azimuth_rad` about the vertical, framing the
// body's height to `fill` of the image height.
Camera front_camera(const Skeleton& skeleton, const BodyModel& body, std::span<const double> frame, int width,
                    int height, double fill = 0.8, double distance_m = 4.0, double azimuth_rad = 0.0);

}  // namespace hypotrack
