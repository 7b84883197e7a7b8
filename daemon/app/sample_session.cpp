#include "app/sample_session.hpp"

#include <cmath>

#include "formats/c3d.hpp"
#include "formats/calibration.hpp"
#include "formats/file_bytes.hpp"
#include "formats/keypoints_csv.hpp"
#include "formats/trc.hpp"
#include "app/alignment_output.hpp"
#include "app/overlay_video.hpp"
#include "sim/camera/observe.hpp"
#include "sim/performer/procedural_performer.hpp"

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

Result<std::vector<std::filesystem::path>> write_sample_session(const std::filesystem::path& dir, bool video) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return Status(ErrorCode::kIo, dir.string() + ": cannot create: " + ec.message());
  sim::PerformerOptions po;
  po.duration_s = 60;
  po.seed = 2024;
  Result<MocapSequence> perf = sim::synthesize_performance(po);
  if (!perf) return perf.status();
  const MocapSequence& mocap = *perf;
  const MarkerSequence markers = joints_as_markers(mocap);
  const CameraCalibration cam = sample_camera();

  // The video starts 5 s into the mocap and runs 54 s at 30 fps.
  constexpr double kVideoStartS = 5.0, kVideoRate = 30.0;
  std::vector<double> mocap_time;
  for (int v = 0; v < static_cast<int>((mocap.duration_s() - kVideoStartS - 1) * kVideoRate); ++v)
    mocap_time.push_back(kVideoStartS + v / kVideoRate);
  const sim::Observation seen = sim::observe(mocap, cam, mocap_time, kVideoRate, sim::DetectorModel::simple(), 7);
  const KeypointSequence& kp = seen.detected;
  const std::string truth = joint_table_csv(joint_table(seen.truth, mocap_time));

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
  if (video) {
    MVALIGN_RETURN_IF_ERROR(write_skeleton_video(seen.truth, cam.intrinsics.width_px, cam.intrinsics.height_px, kVideoRate,
                                                 dir / "sample_video.avi"));
    out.push_back(dir / "sample_video.avi");
  }
  return out;
}

}  // namespace mvalign::app
