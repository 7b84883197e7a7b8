// Camera calibrations: Qualisys .qca.txt, Pose2Sim / Anipose TOML, CMU Panoptic JSON and OpenCV
// YAML. All come out in OpenCV's camera convention (+z forward, y down) with
// cam_from_world in metres and OpenCV distortion (k1, k2, p1, p2, k3), in the world frame of the
// calibration itself. SourceInfo-style notes say what was converted.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "core/camera.hpp"
#include "core/status.hpp"

namespace mvalign {

struct CalibrationSet {
  std::string path;
  std::string format;                 // "qualisys", "toml", "panoptic", "opencv"
  std::vector<CameraCalibration> cameras;
  std::string notes;

  const CameraCalibration* find(std::string_view name) const;
};

// Qualisys: transform x, y, z is the camera centre [mm]; r11..r33 is camera-from-world for a
// camera looking down -z, so R = diag(1, -1, -1) [r]; intrinsics are in sensor sub-pixels (1/64 px).
Result<CalibrationSet> parse_qualisys_qca(std::string_view text, std::string_view name);
// Pose2Sim / Anipose: one table per camera with size, matrix, distortions, rotation (Rodrigues)
// and translation [m].
Result<CalibrationSet> parse_calibration_toml(std::string_view text, std::string_view name);
// CMU Panoptic: cameras[] with K, distCoef, R, t [cm]; `camera_type` keeps "hd", "vga", "kinect" or all ("").
Result<CalibrationSet> parse_panoptic_calibration(std::string_view text, std::string_view name,
                                                  std::string_view camera_type = "");
// OpenCV YAML (as FileStorage writes it; XML is refused with a message). T is taken in metres.
Result<CalibrationSet> parse_opencv_calibration(std::string_view text, std::string_view name);

// By extension: .qca.txt, .toml, .json (Panoptic), .yml/.yaml (OpenCV).
Result<CalibrationSet> read_calibration(const std::filesystem::path& path);

// One camera as OpenCV YAML (camera_matrix, distortion_coefficients, image size, R, T [m]).
std::string write_opencv_calibration(const CameraCalibration& camera);

}  // namespace mvalign
