#include "app/sample_session.hpp"

#include <cmath>

#include "sim/performer/body_model.hpp"
#include "sim/session/session_files.hpp"


namespace mvalign::app {

using Eigen::Vector3d;

MocapSequence sample_performance(double duration_s, double rate_hz) {
  MocapSequence s;
  s.source.path = "built-in sample";
  s.source.format = "sample";
  s.rate_hz = rate_hz;
  s.resize(static_cast<int>(std::lround(duration_s * rate_hz)));
  for (int f = 0; f < s.frame_count; ++f) {
    const double t = f / rate_hz;
    const double phase = 0.5 * (1 - std::cos(2 * M_PI * t / duration_s));  // 0 -> 1 -> 0
    const double sink = 0.07 * 0.5 * (1 - std::cos(4 * M_PI * t / duration_s));
    const double raise = phase * 80.0 * M_PI / 180.0;                          // arm angle from down
    auto put = [&](Joint j, const Vector3d& p) {
      s.joint_in_world_m[MocapSequence::at(f, j)] = p;
      s.valid[MocapSequence::at(f, j)] = 1;
    };
    for (int side : {1, -1}) {  // facing +y with z up, the performer's right is +x
      const bool left = side < 0;
      const Vector3d hip(0.09 * side, 0, 0.93 - sink);
      const Vector3d ankle(0.12 * side, 0, 0.08);
      put(left ? Joint::kLHip : Joint::kRHip, hip);
      put(left ? Joint::kLAnkle : Joint::kRAnkle, ankle);
      put(left ? Joint::kLKnee : Joint::kRKnee, sim::two_link_knee(hip, ankle, 0.44, 0.42, Vector3d::UnitY()));
      const Vector3d shoulder(0.19 * side, 0, 1.43 - sink);
      const Vector3d elbow = shoulder + 0.29 * Vector3d(0.02 * side, std::sin(raise), -std::cos(raise));
      const Vector3d wrist = elbow + 0.25 * Vector3d(0, std::sin(raise * 1.1), -std::cos(raise * 1.1));
      put(left ? Joint::kLShoulder : Joint::kRShoulder, shoulder);
      put(left ? Joint::kLElbow : Joint::kRElbow, elbow);
      put(left ? Joint::kLWrist : Joint::kRWrist, wrist);
    }
    put(Joint::kNeck, {0, 0, 1.47 - sink});
    put(Joint::kHead, {0, 0.02, 1.62 - sink});
  }
  return s;
}

CameraCalibration sample_camera() {
  CameraCalibration c;
  c.name = "sample_cam";
  c.intrinsics = {1280, 720, 1000.0, 1000.0, 640.0, 360.0, {-0.05, 0.01, 0, 0, 0}};
  // 4 m in front of the performer (who faces +y), 1.2 m up, looking back along -y.
  Eigen::Matrix3d R;
  R << -1, 0, 0,   // camera x (right)   = world -x
      0, 0, -1,    // camera y (down)    = world -z
      0, -1, 0;    // camera z (forward) = world -y
  const Vector3d centre(0, 4.0, 1.2);
  c.cam_from_world = Rigid3::from_matrix(R, -R * centre);
  c.has_pose = true;
  return c;
}

Result<std::vector<std::filesystem::path>> write_sample_session(const std::filesystem::path& dir, const SampleOptions& options) {
  sim::SessionOptions o;  // simultaneous, CPM-like detections, 1080p camera
  o.mocap.duration_s = options.duration_s;
  Result<sim::Session> s = sim::synthesize_session(o);
  if (!s) return s.status();
  sim::SessionFileOptions files;
  files.video = options.video;
  return sim::write_session_files(*s, dir, files);
}

}  // namespace mvalign::app
