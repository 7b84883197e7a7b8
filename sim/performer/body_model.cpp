#include "sim/performer/body_model.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

namespace mvalign::sim {

using Eigen::Vector2d;
using Eigen::Vector3d;

namespace {

constexpr double kDeg = M_PI / 180;

Vector3d along_floor(double heading_deg, double forward, double right) {
  const double h = heading_deg * kDeg;
  return forward * Vector3d(-std::sin(h), std::cos(h), 0) + right * Vector3d(std::cos(h), std::sin(h), 0);
}

// The part of `v` perpendicular to the unit vector `u`, normalised; `fallback` when v is along u.
Vector3d perpendicular(const Vector3d& v, const Vector3d& u, const Vector3d& fallback) {
  Vector3d p = v - v.dot(u) * u;
  if (p.norm() < 1e-6) p = fallback - fallback.dot(u) * u;
  return p.normalized();
}

}  // namespace

Status BodyShape::check() const {
  if (!(stature_m > 0.8 && stature_m < 2.4)) return invalid_argument("body stature_m must be in (0.8, 2.4)");
  for (double r : {leg_ratio, arm_ratio, shoulder_ratio, hip_ratio})
    if (!(r > 0.7 && r < 1.3)) return invalid_argument("body proportion ratios must be in (0.7, 1.3)");
  return Status::ok();
}

BodyPose lerp(const BodyPose& a, const BodyPose& b, double u) {
  auto mix = [u](double x, double y) { return x + u * (y - x); };
  BodyPose p;
  for (int s = 0; s < 2; ++s) {
    p.foot_m[s] = a.foot_m[s] + u * (b.foot_m[s] - a.foot_m[s]);
    p.foot_lift_m[s] = mix(a.foot_lift_m[s], b.foot_lift_m[s]);
    p.arm[s] = {mix(a.arm[s].flex_deg, b.arm[s].flex_deg), mix(a.arm[s].abd_deg, b.arm[s].abd_deg),
                mix(a.arm[s].bend_deg, b.arm[s].bend_deg), mix(a.arm[s].reach, b.arm[s].reach)};
  }
  p.weight = mix(a.weight, b.weight);
  p.sink = mix(a.sink, b.sink);
  p.heading_deg = mix(a.heading_deg, b.heading_deg);
  p.waist_deg = mix(a.waist_deg, b.waist_deg);
  p.lean_deg = mix(a.lean_deg, b.lean_deg);
  p.head_deg = mix(a.head_deg, b.head_deg);
  return p;
}

Vector3d two_link_knee(const Vector3d& hip, const Vector3d& ankle, double thigh, double shank, const Vector3d& forward) {
  const Vector3d d = ankle - hip;
  const double L = std::clamp(d.norm(), 1e-6, thigh + shank - 1e-6);
  const double along = (thigh * thigh - shank * shank + L * L) / (2 * L);
  const double out = std::sqrt(std::max(thigh * thigh - along * along, 0.0));
  const Vector3d u = d.normalized();
  return hip + along * u + out * perpendicular(forward, u, Vector3d::UnitY());
}

std::array<Vector3d, kJointCount> pose_joints(const BodyPose& pose, const BodyShape& body) {
  std::array<Vector3d, kJointCount> j;
  auto put = [&j](Joint which, const Vector3d& p) { j[static_cast<std::size_t>(index(which))] = p; };
  const double thigh = body.thigh_m(), shank = body.shank_m(), reach = 0.995 * (thigh + shank);
  const Vector3d forward = along_floor(pose.heading_deg, 1, 0), right = along_floor(pose.heading_deg, 0, 1);
  const double w = std::clamp(pose.weight, 0.0, 1.0);
  const Vector2d over = (1 - w) * pose.foot_m[0] + w * pose.foot_m[1];
  // Upright hip height, lowered by the sink (a deep stance drops the hips ~20% of the leg), then
  // as far as needed for each leg to reach its foot.
  double pelvis_z = body.ankle_height_m() + 0.985 * (thigh + shank) - std::clamp(pose.sink, 0.0, 1.2) * 0.2 * (thigh + shank);
  std::array<Vector3d, 2> hip, ankle;
  for (int s = 0; s < 2; ++s) {
    const double side = s == 0 ? -1 : 1;
    hip[s] = Vector3d(over.x(), over.y(), 0) + side * body.hip_half_m() * right;
    ankle[s] = Vector3d(pose.foot_m[s].x(), pose.foot_m[s].y(), body.ankle_height_m() + std::max(pose.foot_lift_m[s], 0.0));
    const double horizontal = (ankle[s] - hip[s]).head<2>().norm();
    if (horizontal < reach) pelvis_z = std::min(pelvis_z, ankle[s].z() + std::sqrt(reach * reach - horizontal * horizontal));
  }
  for (int s = 0; s < 2; ++s) {
    hip[s].z() = pelvis_z;
    const Vector3d d = ankle[s] - hip[s];
    if (d.norm() > reach) ankle[s] = hip[s] + d.normalized() * reach;  // a stance too wide: the foot slides in
    const Vector3d knee = two_link_knee(hip[s], ankle[s], thigh, shank, forward);
    put(s == 0 ? Joint::kLHip : Joint::kRHip, hip[s]);
    put(s == 0 ? Joint::kLKnee : Joint::kRKnee, knee);
    put(s == 0 ? Joint::kLAnkle : Joint::kRAnkle, ankle[s]);
  }
  const Vector3d pelvis = 0.5 * (hip[0] + hip[1]);
  // Shoulders turn with the waist; the trunk leans forwards about the shoulders' right axis.
  const double shoulders_deg = pose.heading_deg + pose.waist_deg;
  const Vector3d s_forward = along_floor(shoulders_deg, 1, 0), s_right = along_floor(shoulders_deg, 0, 1);
  const double lean = pose.lean_deg * kDeg;
  const Vector3d up = std::cos(lean) * Vector3d::UnitZ() + std::sin(lean) * s_forward;
  const Vector3d front = std::cos(lean) * s_forward - std::sin(lean) * Vector3d::UnitZ();
  const Vector3d neck = pelvis + body.trunk_m() * up;
  put(Joint::kNeck, neck);
  const Vector3d look = perpendicular(along_floor(shoulders_deg + pose.head_deg, 1, 0), up, front);
  put(Joint::kHead, neck + body.head_m() * up + 0.025 * body.stature_m * look);
  for (int s = 0; s < 2; ++s) {
    const double side = s == 0 ? -1 : 1;
    const ArmPose& a = pose.arm[s];
    const Vector3d shoulder = neck - 0.02 * body.stature_m * up + side * body.shoulder_half_m() * s_right;
    const double flex = a.flex_deg * kDeg, abd = a.abd_deg * kDeg, bend = a.bend_deg * kDeg;
    const Vector3d raised = std::cos(flex) * -up + std::sin(flex) * front;
    const Vector3d upper = (std::cos(abd) * raised + std::sin(abd) * side * s_right).normalized();
    const Vector3d elbow = shoulder + body.upper_arm_m() * upper;
    const Vector3d plane = perpendicular(front + a.reach * up, upper, up);
    const Vector3d wrist = elbow + body.forearm_m() * (std::cos(bend) * upper + std::sin(bend) * plane);
    put(s == 0 ? Joint::kLShoulder : Joint::kRShoulder, shoulder);
    put(s == 0 ? Joint::kLElbow : Joint::kRElbow, elbow);
    put(s == 0 ? Joint::kLWrist : Joint::kRWrist, wrist);
  }
  return j;
}

}  // namespace mvalign::sim
