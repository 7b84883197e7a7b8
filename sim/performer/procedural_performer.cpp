#include "sim/performer/procedural_performer.hpp"

#include <Eigen/Geometry>
#include <cmath>
#include <random>
#include <vector>

#include "sim/performer/smooth_process.hpp"

namespace mvalign::sim {

using Eigen::Vector3d;

Status PerformerOptions::check() const {
  if (!(duration_s > 0 && duration_s <= 7200)) return invalid_argument("duration_s must be in (0, 7200]");
  if (!(rate_hz > 0 && rate_hz <= 2000)) return invalid_argument("rate_hz must be in (0, 2000]");
  if (!(stature_m > 0.5 && stature_m < 2.5)) return invalid_argument("stature_m must be in (0.5, 2.5)");
  if (!(amplitude > 0 && amplitude <= 1.5)) return invalid_argument("amplitude must be in (0, 1.5]");
  if (!(tempo > 0.2 && tempo < 5)) return invalid_argument("tempo must be in (0.2, 5)");
  if (!(floor_range_m >= 0 && floor_range_m < 10)) return invalid_argument("floor_range_m must be in [0, 10)");
  return Status::ok();
}

Result<MocapSequence> synthesize_performance(const PerformerOptions& o) {
  MVALIGN_RETURN_IF_ERROR(o.check());
  std::mt19937 rng(o.seed);
  const double s = o.stature_m / 1.70, a = o.amplitude;
  // Segment lengths of a 1.70 m adult [m].
  const double thigh = 0.43 * s, shank = 0.42 * s, upper_arm = 0.29 * s, forearm = 0.26 * s;
  const double hip_half = 0.09 * s, shoulder_half = 0.19 * s, ankle_height = 0.08 * s;
  const double hip_height = ankle_height + (thigh + shank) * 0.995, neck_above_hip = 0.52 * s, head_above_neck = 0.15 * s;
  // Motion channels (periods in seconds at tempo 1: Taiji moves take a few seconds each).
  const SmoothProcess walk_x(rng, 8, 40), walk_y(rng, 8, 40), turn(rng, 6, 30), sink(rng, 3, 12), shift(rng, 2, 8),
      lean(rng, 3, 10), arm_l(rng, 2, 9), arm_r(rng, 2, 9), abd_l(rng, 2, 10), abd_r(rng, 2, 10), elb_l(rng, 1.5, 6),
      elb_r(rng, 1.5, 6), lift(rng, 3, 14), head_turn(rng, 2, 8);
  MocapSequence m;
  m.source.path = "procedural performer seed " + std::to_string(o.seed);
  m.source.format = "synthetic";
  m.source.units = "m";
  m.source.up_axis = "Z";
  m.rate_hz = o.rate_hz;
  m.resize(static_cast<int>(std::lround(o.duration_s * o.rate_hz)));
  for (int f = 0; f < m.frame_count; ++f) {
    const double t = f / o.rate_hz * o.tempo;
    const double heading = 1.2 * turn(t);                           // [rad] about +z
    const Eigen::Matrix3d R = Eigen::AngleAxisd(heading, Vector3d::UnitZ()).toRotationMatrix();
    const Vector3d right = R * Vector3d::UnitX(), forward = R * Vector3d::UnitY();
    const Vector3d root(o.floor_range_m * walk_x(t), o.floor_range_m * walk_y(t), 0);
    const double depth = a * 0.06 * s * (1 + sink(t));              // sinking, 0-12 cm
    const double weight = 0.07 * s * shift(t);                      // weight shift towards one foot
    const Vector3d pelvis = root + weight * right + Vector3d(0, 0, hip_height - depth);
    // Feet: both on the floor except a slow knee lift of the unweighted leg when `lift` peaks.
    const double lifting = std::max(0.0, lift(t) - 0.55) / 0.45;    // 0..1
    auto put = [&](Joint j, const Vector3d& p) {
      m.joint_in_world_m[MocapSequence::at(f, j)] = p;
      m.valid[MocapSequence::at(f, j)] = 1;
    };
    for (int side : {1, -1}) {  // +1 right, -1 left
      const bool is_right_side = side > 0;
      const Vector3d hip = pelvis + side * hip_half * right;
      Vector3d ankle = root + side * (hip_half + 0.03 * s) * right + Vector3d(0, 0, ankle_height);
      const bool free_leg = (weight > 0) != is_right_side;          // the leg away from the weight
      if (free_leg && lifting > 0) ankle += a * lifting * (0.25 * s * Vector3d::UnitZ() + 0.12 * s * forward);
      // Keep the ankle reachable from the hip.
      Vector3d d = ankle - hip;
      if (d.norm() > 0.995 * (thigh + shank)) ankle = hip + d.normalized() * 0.995 * (thigh + shank);
      put(is_right_side ? Joint::kRHip : Joint::kLHip, hip);
      put(is_right_side ? Joint::kRAnkle : Joint::kLAnkle, ankle);
      put(is_right_side ? Joint::kRKnee : Joint::kLKnee, two_link_knee(hip, ankle, thigh, shank, forward));
    }
    const Vector3d trunk_up = (Vector3d::UnitZ() + 0.08 * lean(t) * forward).normalized();
    const Vector3d neck = pelvis + neck_above_hip * trunk_up;
    put(Joint::kNeck, neck);
    const double look = 0.5 * head_turn(t);
    put(Joint::kHead, neck + head_above_neck * trunk_up + 0.04 * s * (std::cos(look) * forward + std::sin(look) * right));
    for (int side : {1, -1}) {
      const bool is_right_side = side > 0;
      const Vector3d shoulder = neck - 0.05 * s * trunk_up + side * shoulder_half * right;
      // Flexion 5-115 degrees forward, abduction 0-50 degrees sideways, elbow 10-80 degrees.
      const double flex = (5 + a * 55 * (1 + (is_right_side ? arm_r(t) : arm_l(t)))) * M_PI / 180;
      const double abd = a * 25 * (1 + (is_right_side ? abd_r(t) : abd_l(t))) * M_PI / 180;
      const double bend = (10 + 35 * (1 + (is_right_side ? elb_r(t) : elb_l(t)))) * M_PI / 180;
      const Vector3d upper = (std::cos(flex) * -trunk_up + std::sin(flex) * forward) * std::cos(abd) + std::sin(abd) * side * right;
      const Vector3d elbow = shoulder + upper_arm * upper.normalized();
      // The forearm bends further forward and up from the upper arm.
      const Vector3d fore = (std::cos(bend) * upper.normalized() + std::sin(bend) * (forward + 0.3 * trunk_up).normalized()).normalized();
      put(is_right_side ? Joint::kRShoulder : Joint::kLShoulder, shoulder);
      put(is_right_side ? Joint::kRElbow : Joint::kLElbow, elbow);
      put(is_right_side ? Joint::kRWrist : Joint::kLWrist, elbow + forearm * fore);
    }
  }
  return m;
}

}  // namespace mvalign::sim
