// A kinematic body: a handful of pose parameters (where the feet are, how the weight sits between
// them, how deep the stance sinks, which way the hips and shoulders face, the arm angles) turned
// into the 14 canonical joints of a skeleton with human proportions. Both feet are on the floor
// unless a foot is lifted; the pelvis sinks as far as it must for both legs to reach their feet.
#pragma once

#include <Eigen/Core>
#include <array>

#include "core/joints.hpp"
#include "core/status.hpp"

namespace mvalign::sim {

// Segment lengths scale with stature; the ratios let performers differ in build.
struct BodyShape {
  double stature_m = 1.70;
  double leg_ratio = 1.0;        // thigh and shank relative to a typical adult of this stature
  double arm_ratio = 1.0;        // upper arm and forearm
  double shoulder_ratio = 1.0;   // shoulder width
  double hip_ratio = 1.0;        // pelvis width
  Status check() const;

  double thigh_m() const { return 0.245 * stature_m * leg_ratio; }
  double shank_m() const { return 0.246 * stature_m * leg_ratio; }
  double upper_arm_m() const { return 0.170 * stature_m * arm_ratio; }
  double forearm_m() const { return 0.152 * stature_m * arm_ratio; }
  double hip_half_m() const { return 0.053 * stature_m * hip_ratio; }
  double shoulder_half_m() const { return 0.112 * stature_m * shoulder_ratio; }
  double ankle_height_m() const { return 0.045 * stature_m; }
  double trunk_m() const { return 0.30 * stature_m; }      // hip centre to neck
  double head_m() const { return 0.09 * stature_m; }       // neck to head centre
};

// Arm angles [deg]: flexion raises the arm forwards (0 hanging, 90 horizontal, 180 overhead),
// abduction swings it out sideways (negative: across the body), bend is the elbow angle (0
// straight), and reach tilts the forearm's plane up (positive) or down (negative).
struct ArmPose {
  double flex_deg = 5, abd_deg = 8, bend_deg = 15, reach = 0;
};

// Indexed [0] left, [1] right throughout.
struct BodyPose {
  std::array<Eigen::Vector2d, 2> foot_m{Eigen::Vector2d(-0.1, 0), Eigen::Vector2d(0.1, 0)};  // ankle on the floor (x, y) [m]
  std::array<double, 2> foot_lift_m{0, 0};  // ankle above its floor height [m]
  double weight = 0.5;                      // 0 all on the left foot, 1 all on the right
  double sink = 0;                          // 0 upright .. 1 a deep stance (knees well bent)
  double heading_deg = 0;                   // hips face this way, 0 = +y, positive turns left (about +z)
  double waist_deg = 0;                     // shoulders turned relative to the hips
  double lean_deg = 0;                      // trunk tilted forwards
  std::array<ArmPose, 2> arm{};
  double head_deg = 0;                      // head turned relative to the shoulders
};

BodyPose lerp(const BodyPose& a, const BodyPose& b, double u);

// The canonical joints [m], Z up.
std::array<Eigen::Vector3d, kJointCount> pose_joints(const BodyPose& pose, const BodyShape& body);

// Knee of a two-link leg (thigh, shank [m]) from hip to ankle, bending towards `forward`.
Eigen::Vector3d two_link_knee(const Eigen::Vector3d& hip, const Eigen::Vector3d& ankle, double thigh_m, double shank_m,
                              const Eigen::Vector3d& forward);

}  // namespace mvalign::sim
