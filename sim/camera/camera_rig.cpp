#include "sim/camera/camera_rig.hpp"

#include <Eigen/Geometry>
#include <cmath>

#include "sim/camera/observe.hpp"

namespace mvalign::sim {

using Eigen::Vector2d;
using Eigen::Vector3d;

Status CameraRigOptions::check() const {
  if (width_px < 64 || height_px < 64 || width_px > 16384 || height_px > 16384) return invalid_argument("camera width_px/height_px must be in [64, 16384]");
  if (!(focal_px > 50 && focal_px < 100000)) return invalid_argument("camera focal_px must be in (50, 100000)");
  if (!(height_m > 0 && height_m < 20)) return invalid_argument("camera height_m must be in (0, 20)");
  if (!(distance_m >= 0 && distance_m < 200)) return invalid_argument("camera distance_m must be in [0, 200)");
  if (!(fill > 0.2 && fill <= 1)) return invalid_argument("camera fill must be in (0.2, 1]");
  if (!(std::abs(pan_deg) < 90 && pan_period_s > 1)) return invalid_argument("camera pan_deg must be below 90 and pan_period_s above 1");
  if (!(zoom >= 0 && zoom < 0.5 && zoom_period_s > 1)) return invalid_argument("camera zoom must be in [0, 0.5) and zoom_period_s above 1");
  if (!(std::abs(bump_deg) <= 180)) return invalid_argument("camera bump_deg must be within +-180");
  return Status::ok();
}

CameraCalibration CameraRig::at(double t_s) const {
  CameraCalibration c = nominal;
  if (options.zoom > 0) {
    const double f = 1 + options.zoom * std::sin(2 * M_PI * t_s / options.zoom_period_s);
    c.intrinsics.fx_px *= f;
    c.intrinsics.fy_px *= f;
  }
  if (options.pan_deg != 0) {
    // Rotate about the camera's own vertical axis (image up is world up for our upright camera).
    const double pan = options.pan_deg * M_PI / 180 * std::sin(2 * M_PI * t_s / options.pan_period_s);
    const Eigen::Quaterniond q(Eigen::AngleAxisd(pan, Vector3d::UnitY()));
    const Vector3d centre = nominal.centre_in_world();
    c.cam_from_world.rotation = (q * nominal.cam_from_world.rotation).normalized();
    c.cam_from_world.translation = -(c.cam_from_world.rotation * centre);
  }
  if (options.bump_at_s >= 0 && t_s >= options.bump_at_s) {
    // World points seen from the orbited camera as the old one saw them turned back by the orbit.
    const Eigen::Matrix3d orbit = Eigen::AngleAxisd(options.bump_deg * M_PI / 180, Vector3d::UnitZ()).toRotationMatrix();
    const Eigen::Matrix3d r = c.cam_from_world.rotation.toRotationMatrix();
    c.cam_from_world.translation += r * (looks_at_m - orbit.transpose() * looks_at_m);
    c.cam_from_world.rotation = Eigen::Quaterniond(r * orbit.transpose()).normalized();
  }
  return c;
}

Result<CameraRig> frame_performance(const MocapSequence& m, const CameraRigOptions& o) {
  MVALIGN_RETURN_IF_ERROR(o.check());
  if (m.frame_count == 0) return invalid_argument("cannot frame an empty performance");
  Eigen::AlignedBox3d box;
  std::vector<Vector3d> sample;
  for (int f = 0; f < m.frame_count; f += std::max(1, m.frame_count / 600))
    for (int j = 0; j < kJointCount; ++j)
      if (m.has(f, joint_at(j))) sample.push_back(m.pos(f, joint_at(j))), box.extend(sample.back());
  if (sample.empty()) return invalid_argument("cannot frame a performance without joints");
  const Vector3d centre(box.center().x(), box.center().y(), 0.5 * (box.min().z() + box.max().z()));
  const double az = o.azimuth_deg * M_PI / 180;
  const Vector3d toward(-std::sin(az), std::cos(az), 0);  // from the centre to the camera
  Intrinsics in{o.width_px, o.height_px, o.focal_px, o.focal_px, 0.5 * o.width_px, 0.5 * o.height_px, o.distortion};
  // With pan and zoom the frame moves: keep a margin for the widest swing.
  const double shrink = (1 - o.zoom) * std::cos(std::abs(o.pan_deg) * M_PI / 180);
  auto frames_all = [&](double distance) {
    const CameraCalibration c = look_at(in, centre + distance * toward + Vector3d(0, 0, o.height_m - centre.z()), centre);
    const Vector2d half(0.5 * o.width_px, 0.5 * o.height_px), limit = o.fill * shrink * half;
    for (const Vector3d& p : sample) {
      Vector2d px;
      if (!project(c, p, &px) || ((px - half).cwiseAbs().array() > limit.array()).any()) return false;
    }
    return true;
  };
  double distance = o.distance_m;
  if (distance <= 0) {
    distance = 1.5 + box.sizes().head<2>().norm() / 2;
    while (!frames_all(distance) && distance < 150) distance *= 1.05;
  }
  CameraRig rig;
  rig.options = o;
  rig.nominal = look_at(in, centre + distance * toward + Vector3d(0, 0, o.height_m - centre.z()), centre);
  rig.nominal.name = "sim_cam";
  rig.looks_at_m = centre;
  return rig;
}

}  // namespace mvalign::sim
