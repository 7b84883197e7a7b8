// The camera searches' objective: sum_i w_i min(|p_i - proj(P_i)|, clamp) over a fixed set of
// correspondences, evaluated tens of thousands of times per search. The points are held as
// columns (structure of arrays) so that each evaluation is a few vectorised passes, not a loop of
// 3x3 products and scalar square roots.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "align/spatial/camera_pose.hpp"

namespace mvalign {

class ClampedCost {
 public:
  ClampedCost(const std::vector<Correspondence>& corr, const Intrinsics& intrinsics);
  // cam_from_world = [R | -R c], focal lengths scaled by focal_scale [px].
  double operator()(const Eigen::Matrix3d& R, const Eigen::Vector3d& centre_in_world, double focal_scale, double clamp_px) const;

 private:
  Intrinsics intrinsics_;
  Eigen::ArrayXd x_, y_, z_;  // world points [m]
  Eigen::ArrayXd u_, v_;      // detections [px]
  Eigen::ArrayXd w_;          // weights
  // Scratch of the last evaluation (one search runs on one thread).
  mutable Eigen::ArrayXd cx_, cy_, cz_, dist_, radial_, xy_;
};

}  // namespace mvalign
