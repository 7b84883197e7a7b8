#include "sim/camera/observe.hpp"

#include <algorithm>
#include <cmath>
#include <random>

namespace mvalign::sim {

Observation observe(const MocapSequence& mocap, const CameraCalibration& camera, const std::vector<double>& mocap_time_s,
                    double video_rate_hz, const DetectorNoise& noise, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0, noise.sd_px);
  std::uniform_real_distribution<double> u(0, 1);
  Observation o;
  for (KeypointSequence* k : {&o.detected, &o.truth}) {
    k->rate_hz = video_rate_hz;
    k->layout = "canonical";
    k->image_width_px = camera.intrinsics.width_px;
    k->image_height_px = camera.intrinsics.height_px;
    k->frame_index.reserve(mocap_time_s.size());
    k->keypoints.reserve(mocap_time_s.size() * kJointCount);
  }
  for (std::size_t v = 0; v < mocap_time_s.size(); ++v) {
    const double frame = std::clamp((mocap_time_s[v] - mocap.start_time_s) * mocap.rate_hz, 0.0, mocap.frame_count - 1.0);
    const int f0 = std::min(static_cast<int>(frame), std::max(mocap.frame_count - 2, 0));
    const int f1 = std::min(f0 + 1, mocap.frame_count - 1);
    const double a = frame - f0;
    for (KeypointSequence* k : {&o.detected, &o.truth}) {
      k->frame_index.push_back(static_cast<std::int64_t>(v));
      k->person_count.push_back(1);
    }
    for (int j = 0; j < kJointCount; ++j) {
      const Joint joint = joint_at(j);
      Eigen::Vector2d px;
      const bool seen = mocap.has(f0, joint) && mocap.has(f1, joint) &&
                        project(camera, (1 - a) * mocap.pos(f0, joint) + a * mocap.pos(f1, joint), &px) && px.x() >= 0 &&
                        px.y() >= 0 && px.x() < camera.intrinsics.width_px && px.y() < camera.intrinsics.height_px;
      if (!seen) {
        o.truth.keypoints.push_back({});
        o.detected.keypoints.push_back({});
        continue;
      }
      o.truth.keypoints.push_back({static_cast<float>(px.x()), static_cast<float>(px.y()), 1.0f});
      Keypoint2 d{static_cast<float>(px.x() + g(rng)), static_cast<float>(px.y() + g(rng)), noise.confidence};
      const double r = u(rng);
      if (r < noise.miss_probability) {
        d = {};
      } else if (r < noise.miss_probability + noise.outlier_probability) {
        d = {static_cast<float>(camera.intrinsics.width_px * u(rng)), static_cast<float>(camera.intrinsics.height_px * u(rng)),
             noise.outlier_confidence};
      }
      o.detected.keypoints.push_back(d);
    }
  }
  return o;
}

CameraCalibration look_at(const Intrinsics& intrinsics, const Eigen::Vector3d& centre, const Eigen::Vector3d& target) {
  CameraCalibration c;
  c.intrinsics = intrinsics;
  const Eigen::Vector3d z = (target - centre).normalized();
  const Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ()).normalized();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d R;
  R.row(0) = x;
  R.row(1) = y;
  R.row(2) = z;
  c.cam_from_world = Rigid3::from_matrix(R, -R * centre);
  c.has_pose = true;
  return c;
}

}  // namespace mvalign::sim
