#include "core/camera.hpp"

namespace mvalign {

Eigen::Matrix3d Intrinsics::K() const {
  Eigen::Matrix3d k;
  k << fx_px, 0, cx_px, 0, fy_px, cy_px, 0, 0, 1;
  return k;
}

bool Intrinsics::has_distortion() const {
  for (double d : distortion)
    if (d != 0) return true;
  return false;
}

Rigid3 Rigid3::inverse() const {
  Rigid3 inv;
  inv.rotation = rotation.conjugate();
  inv.translation = -(inv.rotation * translation);
  return inv;
}

Rigid3 Rigid3::from_matrix(const Eigen::Matrix3d& R, const Eigen::Vector3d& t) {
  Rigid3 out;
  out.rotation = Eigen::Quaterniond(R).normalized();
  out.translation = t;
  return out;
}

bool project(const CameraCalibration& cam, const Eigen::Vector3d& point_in_world,
             Eigen::Vector2d* pixel) {
  const Eigen::Vector3d p = cam.cam_from_world * point_in_world;
  if (p.z() <= 1e-9) return false;
  const Intrinsics& in = cam.intrinsics;
  const Eigen::Vector2d xd = distort(in.distortion, p.head<2>() / p.z());
  *pixel = {in.fx_px * xd.x() + in.cx_px, in.fy_px * xd.y() + in.cy_px};
  return true;
}

Eigen::Vector2d undistort_to_normalised(const Intrinsics& intr, const Eigen::Vector2d& pixel) {
  const Eigen::Vector2d xd((pixel.x() - intr.cx_px) / intr.fx_px,
                           (pixel.y() - intr.cy_px) / intr.fy_px);
  Eigen::Vector2d x = xd;
  // Fixed-point iteration: converges for the mild distortion of real lenses.
  for (int i = 0; i < 20; ++i) x -= distort(intr.distortion, x) - xd;
  return x;
}

}  // namespace mvalign
