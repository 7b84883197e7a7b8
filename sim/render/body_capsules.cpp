#include "sim/render/body_capsules.hpp"

#include <algorithm>
#include <cmath>

namespace mvalign::sim {

using Eigen::Vector3d;

std::vector<Capsule> body_capsules(const std::array<Vector3d, kJointCount>& p, double stature_m) {
  const double s = stature_m / 1.70;
  auto at = [&p](Joint j) { return p[static_cast<std::size_t>(index(j))]; };
  auto capsule = [&](Joint a, Joint b, double r) { return Capsule{a, b, at(a), at(b), r * s}; };
  std::vector<Capsule> c = {
      capsule(Joint::kLShoulder, Joint::kLHip, 0.085), capsule(Joint::kRShoulder, Joint::kRHip, 0.085),
      capsule(Joint::kLHip, Joint::kLKnee, 0.075),     capsule(Joint::kLKnee, Joint::kLAnkle, 0.055),
      capsule(Joint::kRHip, Joint::kRKnee, 0.075),     capsule(Joint::kRKnee, Joint::kRAnkle, 0.055),
      capsule(Joint::kLShoulder, Joint::kLElbow, 0.05), capsule(Joint::kLElbow, Joint::kLWrist, 0.04),
      capsule(Joint::kRShoulder, Joint::kRElbow, 0.05), capsule(Joint::kRElbow, Joint::kRWrist, 0.04),
      capsule(Joint::kNeck, Joint::kHead, 0.045),
  };
  // The trunk's middle, between the two sides, and the head.
  const Vector3d pelvis = 0.5 * (at(Joint::kLHip) + at(Joint::kRHip));
  c.push_back({Joint::kNeck, Joint::kNeck, at(Joint::kNeck) + 0.2 * (pelvis - at(Joint::kNeck)), pelvis, 0.1 * s});
  c.push_back({Joint::kHead, Joint::kHead, at(Joint::kHead), at(Joint::kHead), 0.1 * s});
  return c;
}

double segment_distance(const Vector3d& p0, const Vector3d& p1, const Vector3d& q0, const Vector3d& q1, double* s_out) {
  const Vector3d d1 = p1 - p0, d2 = q1 - q0, r = p0 - q0;
  const double a = d1.squaredNorm(), e = d2.squaredNorm(), f = d2.dot(r);
  double s = 0, t = 0;
  if (a < 1e-12 && e < 1e-12) {
    s = t = 0;
  } else if (a < 1e-12) {
    t = std::clamp(f / e, 0.0, 1.0);
  } else {
    const double c = d1.dot(r);
    if (e < 1e-12) {
      s = std::clamp(-c / a, 0.0, 1.0);
    } else {
      const double b = d1.dot(d2), denom = a * e - b * b;
      s = denom > 1e-12 ? std::clamp((b * f - c * e) / denom, 0.0, 1.0) : 0.0;
      t = (b * s + f) / e;
      if (t < 0) {
        t = 0;
        s = std::clamp(-c / a, 0.0, 1.0);
      } else if (t > 1) {
        t = 1;
        s = std::clamp((b - c) / a, 0.0, 1.0);
      }
    }
  }
  if (s_out) *s_out = s;
  return (p0 + s * d1 - (q0 + t * d2)).norm();
}

bool is_hidden(const std::vector<Capsule>& capsules, const Vector3d& eye, Joint j, const Vector3d& joint) {
  const double sight = (joint - eye).norm();
  for (const Capsule& c : capsules) {
    if (c.from == j || c.to == j) continue;
    double unused;
    if (segment_distance(joint, joint, c.a, c.b, &unused) <= c.radius_m) continue;  // inside it
    double s;
    const double d = segment_distance(eye, joint, c.a, c.b, &s);
    if (d < c.radius_m && s * sight < sight - c.radius_m) return true;
  }
  return false;
}

}  // namespace mvalign::sim
