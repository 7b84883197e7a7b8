#include "app/sample_session.hpp"

#include <cmath>
#include <cstdio>
#include <random>

#include "formats/c3d.hpp"
#include "formats/calibration.hpp"
#include "formats/file_bytes.hpp"
#include "formats/keypoints_csv.hpp"
#include "formats/trc.hpp"
#include "sim/performer/procedural_performer.hpp"

namespace mvalign::app {
namespace {

using Eigen::Vector3d;

// Knee of a two-link leg in the sagittal plane, bending forward (+y).
Vector3d knee_between(const Vector3d& hip, const Vector3d& ankle, double thigh_m, double shank_m) {
  const Vector3d d = ankle - hip;
  const double L = std::min(d.norm(), thigh_m + shank_m - 1e-6);
  const double along = (thigh_m * thigh_m - shank_m * shank_m + L * L) / (2 * L);
  const double out = std::sqrt(std::max(thigh_m * thigh_m - along * along, 0.0));
  const Vector3d u = d.normalized();
  const Vector3d forward = (Vector3d::UnitY() - Vector3d::UnitY().dot(u) * u).normalized();
  return hip + along * u + out * forward;
}

MarkerSequence as_markers(const MocapSequence& s) {
  MarkerSequence m;
  for (int j = 0; j < kJointCount; ++j) m.names.emplace_back(joint_name(joint_at(j)));
  m.rate_hz = s.rate_hz;
  m.first_frame = 1;
  m.resize(s.frame_count);
  m.position_m = s.joint_in_world_m;
  m.valid = s.valid;
  return m;
}

}  // namespace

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
      put(left ? Joint::kLKnee : Joint::kRKnee, knee_between(hip, ankle, 0.44, 0.42));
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

Result<std::vector<std::filesystem::path>> write_sample_session(const std::filesystem::path& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return Status(ErrorCode::kIo, dir.string() + ": cannot create: " + ec.message());
  sim::PerformerOptions po;
  po.duration_s = 60;
  po.seed = 2024;
  Result<MocapSequence> perf = sim::synthesize_performance(po);
  if (!perf) return perf.status();
  const MocapSequence& mocap = *perf;
  const MarkerSequence markers = as_markers(mocap);
  const CameraCalibration cam = sample_camera();

  KeypointSequence kp;
  kp.rate_hz = 30.0;
  kp.layout = "canonical";
  constexpr double kVideoStartS = 5.0;
  const int video_frames = static_cast<int>((mocap.duration_s() - kVideoStartS - 1) * kp.rate_hz);
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0, 4.0);
  std::uniform_real_distribution<double> u(0, 1);
  std::string truth = "video_frame,mocap_time_s";
  for (int j = 0; j < kJointCount; ++j) truth += "," + std::string(joint_name(joint_at(j))) + "_x," + std::string(joint_name(joint_at(j))) + "_y";
  truth += "\n";
  char buf[64];
  for (int v = 0; v < video_frames; ++v) {
    const double t = kVideoStartS + v / kp.rate_hz;
    const double frame = t * mocap.rate_hz;
    const int f0 = std::min(static_cast<int>(frame), mocap.frame_count - 2);
    const double a = frame - f0;
    kp.frame_index.push_back(v);
    kp.person_count.push_back(1);
    std::snprintf(buf, sizeof buf, "%d,%.6f", v, t);
    truth += buf;
    for (int j = 0; j < kJointCount; ++j) {
      const Vector3d p = (1 - a) * mocap.pos(f0, joint_at(j)) + a * mocap.pos(f0 + 1, joint_at(j));
      Eigen::Vector2d px;
      Keypoint2 k;
      if (project(cam, p, &px)) {
        std::snprintf(buf, sizeof buf, ",%.3f,%.3f", px.x(), px.y());
        truth += buf;
        k = {static_cast<float>(px.x() + noise(rng)), static_cast<float>(px.y() + noise(rng)), 0.8f};
        if (u(rng) < 0.03) k = {};
        else if (u(rng) < 0.01) k = {static_cast<float>(cam.intrinsics.width_px * u(rng)), static_cast<float>(cam.intrinsics.height_px * u(rng)), 0.4f};
      } else {
        truth += ",,";
      }
      kp.keypoints.push_back(k);
    }
    truth += "\n";
  }

  const std::vector<std::pair<std::filesystem::path, std::string>> files = {
      {dir / "sample_mocap.c3d", write_c3d(markers)},
      {dir / "sample_mocap.trc", write_trc(markers, "sample_mocap.trc")},
      {dir / "sample_keypoints.csv", write_keypoints_csv(kp)},
      {dir / "sample_camera.yml", write_opencv_calibration(cam)},
      {dir / "sample_truth.csv", truth},
  };
  std::vector<std::filesystem::path> out;
  for (const auto& [path, bytes] : files) {
    MVALIGN_RETURN_IF_ERROR(write_file_atomic(path, bytes));
    out.push_back(path);
  }
  return out;
}

}  // namespace mvalign::app
