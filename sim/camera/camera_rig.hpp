// The simulated camera: intrinsics with lens distortion, placed to frame the whole performance,
// optionally panning and zooming slowly during the take (so its pose is per frame).
#pragma once

#include <array>
#include <vector>

#include "core/camera.hpp"
#include "core/sequence.hpp"
#include "core/status.hpp"

namespace mvalign::sim {

struct CameraRigOptions {
  int width_px = 1920, height_px = 1080;
  double focal_px = 1500;              // fx = fy
  std::array<double, 5> distortion{-0.08, 0.02, 0, 0, 0};  // OpenCV k1 k2 p1 p2 k3
  double azimuth_deg = 0;              // 0: in front of a performer facing +y; positive moves the camera to their left
  double height_m = 1.3;               // lens above the floor [m]
  double distance_m = 0;               // from the performance's centre [m]; 0: the nearest that frames it all
  double fill = 0.85;                  // auto distance: the performance spans at most this share of the image
  double pan_deg = 0, pan_period_s = 40;     // slow pan about the vertical axis, amplitude [deg]
  double zoom = 0, zoom_period_s = 60;       // focal length swings by +- this fraction
  // The tripod moved: from bump_at_s on [s of video], the camera stands bump_deg further round
  // the performance (orbiting the point it looks at); < 0: never.
  double bump_at_s = -1, bump_deg = 0;
  Status check() const;
};

struct CameraRig {
  CameraCalibration nominal;           // the camera at time 0 (what a calibration file would hold)
  CameraRigOptions options;
  Eigen::Vector3d looks_at_m = Eigen::Vector3d::Zero();  // the performance's centre [m]
  CameraCalibration at(double t_s) const;  // with pan and zoom at video time t [s]
};

// Places the camera so that every joint of `performance` stays in the image.
Result<CameraRig> frame_performance(const MocapSequence& performance, const CameraRigOptions& options);

}  // namespace mvalign::sim
