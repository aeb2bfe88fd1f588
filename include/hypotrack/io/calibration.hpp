#pragma once
// Camera calibration files: OpenCV FileStorage YAML (read/write) and Qualisys .qca import.
#include <filesystem>
#include <vector>

#include "hypotrack/model/camera.hpp"

namespace hypotrack {

// OpenCV FileStorage YAML (starts with "%YAML:1.0"). Layout in docs/formats.md:
//   cameras: [ {name, image_width, image_height, camera_matrix (3x3 opencv-matrix),
//               distortion_coefficients (5x1), rotation (3x3), translation (3x1, metres),
//               orthographic (0/1)} ... ]
std::vector<Camera> read_calibration(const std::filesystem::path& path);
void write_calibration(const std::filesystem::path& path, const std::vector<Camera>& cameras);

// Qualisys calibration XML (e.g. Pose2Sim's Calib.qca.txt), converted to the OpenCV
// convention in metres with Y up.
std::vector<Camera> import_qualisys(const std::filesystem::path& path);

}  // namespace hypotrack
