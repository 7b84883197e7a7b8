// The body as solid shapes: limbs and trunk sides as capsules, the head as a sphere (a capsule of
// zero length). The renderer draws them; the detector model tests them for self-occlusion.
#pragma once

#include <Eigen/Core>
#include <array>
#include <vector>

#include "core/joints.hpp"

namespace mvalign::sim {

struct Capsule {
  Joint from, to;                // its end joints
  Eigen::Vector3d a, b;          // axis end points [m]
  double radius_m;
};

// Capsules of a body of stature `stature_m` from its joints [m].
std::vector<Capsule> body_capsules(const std::array<Eigen::Vector3d, kJointCount>& joint_in_world, double stature_m);

// True when the line of sight from `eye` to joint `j` passes through a capsule in front of it
// (capsules ending at `j`, or containing it, do not hide it).
bool is_hidden(const std::vector<Capsule>& capsules, const Eigen::Vector3d& eye, Joint j, const Eigen::Vector3d& joint_in_world);

// Closest distance between segments [p0, p1] and [q0, q1]; *s is the parameter on the first (0..1).
double segment_distance(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, const Eigen::Vector3d& q0,
                        const Eigen::Vector3d& q1, double* s);

}  // namespace mvalign::sim
