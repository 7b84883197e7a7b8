#include "align/spatial/clamped_cost.hpp"

namespace mvalign {

ClampedCost::ClampedCost(const std::vector<Correspondence>& corr, const Intrinsics& intrinsics) : intrinsics_(intrinsics) {
  const auto n = static_cast<Eigen::Index>(corr.size());
  for (Eigen::ArrayXd* a : {&x_, &y_, &z_, &u_, &v_, &w_, &cx_, &cy_, &cz_, &dist_, &radial_, &xy_}) a->resize(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const Correspondence& k = corr[static_cast<std::size_t>(i)];
    x_[i] = k.point_in_world.x();
    y_[i] = k.point_in_world.y();
    z_[i] = k.point_in_world.z();
    u_[i] = k.pixel.x();
    v_[i] = k.pixel.y();
    w_[i] = k.weight;
  }
}

double ClampedCost::operator()(const Eigen::Matrix3d& R, const Eigen::Vector3d& centre_in_world, double focal_scale, double clamp_px) const {
  const Eigen::Vector3d t = -R * centre_in_world;
  cx_ = R(0, 0) * x_ + R(0, 1) * y_ + R(0, 2) * z_ + t.x();
  cy_ = R(1, 0) * x_ + R(1, 1) * y_ + R(1, 2) * z_ + t.y();
  cz_ = R(2, 0) * x_ + R(2, 1) * y_ + R(2, 2) * z_ + t.z();
  // Points behind the camera cost the clamp; their division is kept finite and then discarded.
  dist_ = cz_.max(1e-6).inverse();
  cx_ *= dist_;
  cy_ *= dist_;
  if (intrinsics_.has_distortion()) {  // distort() (core/camera.hpp) on columns; ClampedCost's test holds them equal
    const std::array<double, 5>& k = intrinsics_.distortion;
    dist_ = cx_.square() + cy_.square();  // r^2
    radial_ = 1 + dist_ * (k[0] + dist_ * (k[1] + dist_ * k[4]));
    xy_ = cx_ * cy_;
    cx_ = cx_ * radial_ + 2 * k[2] * xy_ + k[3] * (dist_ + 2 * cx_.square());
    cy_ = cy_ * radial_ + k[2] * (dist_ + 2 * cy_.square()) + 2 * k[3] * xy_;
  }
  const double fx = intrinsics_.fx_px * focal_scale, fy = intrinsics_.fy_px * focal_scale;
  dist_ = ((fx * cx_ + (intrinsics_.cx_px - u_)).square() + (fy * cy_ + (intrinsics_.cy_px - v_)).square()).sqrt().min(clamp_px);
  dist_ = (cz_ > 1e-6).select(dist_, clamp_px);
  return (w_ * dist_).sum();
}

}  // namespace mvalign
