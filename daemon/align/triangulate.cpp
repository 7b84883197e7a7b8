#include "align/triangulate.hpp"

#include <Eigen/SVD>

namespace mvalign {

bool triangulate_dlt(std::span<const Observation2> observations, Eigen::Vector3d* point_in_world) {
  if (observations.size() < 2) return false;
  Eigen::MatrixXd A(2 * observations.size(), 4);
  for (std::size_t i = 0; i < observations.size(); ++i) {
    const Observation2& o = observations[i];
    const Eigen::Vector2d xn = undistort_to_normalised(o.camera->intrinsics, o.pixel);
    Eigen::Matrix<double, 3, 4> P;
    P.leftCols<3>() = o.camera->cam_from_world.rotation.toRotationMatrix();
    P.col(3) = o.camera->cam_from_world.translation;
    const auto r = static_cast<Eigen::Index>(2 * i);
    A.row(r) = o.weight * (xn.x() * P.row(2) - P.row(0));
    A.row(r + 1) = o.weight * (xn.y() * P.row(2) - P.row(1));
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeFullV);
  const Eigen::Vector4d X = svd.matrixV().col(3);
  if (std::abs(X.w()) < 1e-12) return false;
  *point_in_world = X.head<3>() / X.w();
  return true;
}

}  // namespace mvalign
