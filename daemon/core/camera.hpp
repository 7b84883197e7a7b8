// Pinhole camera with OpenCV's radial-tangential distortion (k1, k2, p1, p2, k3).
// Camera frame: +z forward, +x right, +y down (OpenCV). World: the mocap world [m], Z up.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <string>

namespace mvalign {

struct Intrinsics {
  int width_px = 0, height_px = 0;
  double fx_px = 0, fy_px = 0, cx_px = 0, cy_px = 0;
  std::array<double, 5> distortion{};  // k1, k2, p1, p2, k3

  Eigen::Matrix3d K() const;
  bool has_distortion() const;
};

// A rigid transform target_from_source: x_in_target = rotation * x_in_source + translation.
struct Rigid3 {
  Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();  // [m]

  Eigen::Vector3d operator*(const Eigen::Vector3d& x) const { return rotation * x + translation; }
  Rigid3 inverse() const;
  static Rigid3 from_matrix(const Eigen::Matrix3d& R, const Eigen::Vector3d& t);
};

struct CameraCalibration {
  std::string name;
  Intrinsics intrinsics;
  Rigid3 cam_from_world;
  bool has_pose = false;          // false: intrinsics only

  Eigen::Vector3d centre_in_world() const { return cam_from_world.inverse().translation; }
};

// Distorts a normalised image point (x/z, y/z) with the OpenCV model.
// Inline: project() and the camera's LM refinement call it for every point (the MCMC's cost has
// its own form on columns, align/spatial/clamped_cost.cpp, tested against project()).
inline Eigen::Vector2d distort(const std::array<double, 5>& k, const Eigen::Vector2d& xn) {
  const double x = xn.x(), y = xn.y();
  const double r2 = x * x + y * y;
  const double radial = 1 + r2 * (k[0] + r2 * (k[1] + r2 * k[4]));
  return {x * radial + 2 * k[2] * x * y + k[3] * (r2 + 2 * x * x), y * radial + k[2] * (r2 + 2 * y * y) + 2 * k[3] * x * y};
}
// Pixel coordinates of a world point; false when it lies behind the camera.
bool project(const CameraCalibration& cam, const Eigen::Vector3d& point_in_world,
             Eigen::Vector2d* pixel);
// Undistorted normalised coordinates of a pixel (iterative inversion of distort()).
Eigen::Vector2d undistort_to_normalised(const Intrinsics& intr, const Eigen::Vector2d& pixel);

}  // namespace mvalign
