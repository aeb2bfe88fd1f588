#pragma once
// Camera calibration files: OpenCV FileStorage YAML (read/write) and Qualisys .qca import.
// Files keep OpenCV's pixel convention (pixel centres at integer coordinates); a Camera in
// memory has them at (u + 0.5, v + 0.5), so reading adds 0.5 to the principal point and
// writing subtracts it (docs/cameras.md).
#include <filesystem>
#include <opencv2/core/mat.hpp>
#include <opencv2/core/matx.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "hypotrack/model/camera.hpp"

namespace hypotrack {

// OpenCV FileStorage YAML (starts with "%YAML:1.0"). Layout in docs/cameras.md:
//   cameras: [ {name, image_width, image_height, camera_matrix (3x3 opencv-matrix),
//               distortion_coefficients (5x1), rotation (3x3), translation (3x1, metres),
//               orthographic (0/1)} ... ]
// Every camera is validated; errors name the file and the camera.
std::vector<Camera> read_calibration(const std::filesystem::path& path);
// The same from the file's text; `name_for_errors` stands for the file in messages.
std::vector<Camera> parse_calibration(std::string_view text, const std::filesystem::path& name_for_errors);
// Validates, then writes through a temporary file (no partial output).
void write_calibration(const std::filesystem::path& path, const std::vector<Camera>& cameras);

// Qualisys calibration XML (e.g. Pose2Sim's Calib.qca.txt), converted to the OpenCV
// convention in metres with Y up. Image sizes come from each camera's fov_video.
std::vector<Camera> import_qualisys(const std::filesystem::path& path);
std::vector<Camera> parse_qualisys(std::string_view text, const std::filesystem::path& name_for_errors);

// Either kind by its name: .yaml, .yml or .json read_calibration, anything else import_qualisys.
std::vector<Camera> read_cameras(const std::filesystem::path& path);

// A video may hold less than the calibrated field of view (Pose2Sim's cam01 is 1080 wide
// against a 1088-pixel fov, an encoder's 16-pixel alignment): the frame is the fov's top-left
// part, so K stays and the size becomes the video's. A video larger than the fov, or lacking
// more than kMaxCropPixels of a side (another size, e.g. a scaled copy), is an Error naming
// `where`, both sizes and the camera. Every command that pairs videos with a calibration fits
// them here.
inline constexpr int kMaxCropPixels = 16;
void fit_to_video(Camera& camera, int video_width, int video_height, const std::string& where);

// The parameters in OpenCV's own convention, for cv::projectPoints, cv::undistort and friends.
cv::Matx33d opencv_camera_matrix(const Camera& camera);  // principal point less 0.5
cv::Mat opencv_distortion(const Camera& camera);          // 1x5 CV_64F: k1 k2 p1 p2 k3
cv::Matx33d opencv_rotation(const Camera& camera);        // R, row-major
cv::Vec3d opencv_translation(const Camera& camera);

}  // namespace hypotrack
