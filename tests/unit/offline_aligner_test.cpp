#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include "align/pipeline/offline_aligner.hpp"
#include "sim/performer/procedural_performer.hpp"

namespace mvalign {
namespace {

CameraCalibration scene_camera() {
  CameraCalibration c;
  c.intrinsics = {1280, 720, 1000, 1000, 640, 360, {-0.05, 0.01, 0, 0, 0}};
  const Eigen::Vector3d centre(1.5, -5.0, 1.3), target(0, 0, 0.9);
  const Eigen::Vector3d z = (target - centre).normalized();
  const Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ()).normalized();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d R;
  R.row(0) = x; R.row(1) = y; R.row(2) = z;
  c.cam_from_world = Rigid3::from_matrix(R, -R * centre);
  c.has_pose = true;
  return c;
}

struct Scene {
  MocapSequence mocap;
  KeypointSequence detections, truth;
  std::vector<double> true_mocap_time;  // per video frame
  CameraCalibration camera;
};

// Simultaneous pairing (the video shows the captured performance) through a known camera, at
// 30 fps, `offset_s` into the mocap, optionally with a slow nonlinear warp (another take).
Scene make_scene(double warp_amplitude_s, std::uint32_t seed) {
  Scene s;
  sim::PerformerOptions po;
  po.duration_s = 70;
  po.seed = seed;
  s.mocap = *sim::synthesize_performance(po);
  s.camera = scene_camera();
  std::mt19937 rng(seed + 100);
  std::normal_distribution<double> g(0, 1);
  std::uniform_real_distribution<double> u(0, 1);
  const double rate = 30, offset_s = 6.0;
  const int frames = 50 * 30;
  for (KeypointSequence* k : {&s.detections, &s.truth}) {
    k->rate_hz = rate;
    k->image_width_px = 1280;
    k->image_height_px = 720;
  }
  for (int v = 0; v < frames; ++v) {
    const double tv = v / rate;
    const double tm = tv + offset_s + warp_amplitude_s * std::sin(2 * M_PI * tv / 23.0);
    s.true_mocap_time.push_back(tm);
    std::array<Eigen::Vector3d, kJointCount> joints;
    std::array<bool, kJointCount> valid;
    mocap_joints_at(s.mocap, tm * s.mocap.rate_hz, &joints, &valid);
    for (KeypointSequence* k : {&s.detections, &s.truth}) {
      k->frame_index.push_back(v);
      k->person_count.push_back(1);
    }
    for (int j = 0; j < kJointCount; ++j) {
      Eigen::Vector2d px;
      const bool ok = project(s.camera, joints[static_cast<std::size_t>(j)], &px);
      s.truth.keypoints.push_back(ok ? Keypoint2{static_cast<float>(px.x()), static_cast<float>(px.y()), 1.0f} : Keypoint2{});
      Keypoint2 d{static_cast<float>(px.x() + 4 * g(rng)), static_cast<float>(px.y() + 4 * g(rng)), 0.8f};
      if (u(rng) < 0.05) d = {};                                                                   // missed
      else if (u(rng) < 0.02) d = {static_cast<float>(1280 * u(rng)), static_cast<float>(720 * u(rng)), 0.5f};  // outlier
      s.detections.keypoints.push_back(ok ? d : Keypoint2{});
    }
  }
  return s;
}

struct Errors { double temporal_median_ms, temporal_p95_ms, spatial_mean_px, spatial_median_px; };

Errors evaluate(const Scene& s, const AlignmentRecord& rec) {
  std::vector<double> dt, dx;
  for (std::size_t r = 0; r < rec.frames.size(); ++r) {
    dt.push_back(std::abs(rec.frames[r].mocap_time_s - s.true_mocap_time[r]) * 1e3);
    for (int j = 0; j < kJointCount; ++j) {
      const Keypoint2& t = s.truth.keypoints[KeypointSequence::at(static_cast<int>(r), joint_at(j))];
      if (t.confidence <= 0) continue;
      dx.push_back((rec.frames[r].projected_px[static_cast<std::size_t>(j)] - Eigen::Vector2d(t.x_px, t.y_px)).norm());
    }
  }
  auto pct = [](std::vector<double> v, double q) {
    std::sort(v.begin(), v.end());
    return v[static_cast<std::size_t>(q * (v.size() - 1))];
  };
  double mean = 0;
  for (double d : dx) mean += d;
  return {pct(dt, 0.5), pct(dt, 0.95), mean / static_cast<double>(dx.size()), pct(dx, 0.5)};
}

TEST(OfflineAligner, SimultaneousPairingMeetsThePaper) {
  const Scene s = make_scene(0.0, 3);
  AlignInput in{&s.mocap, &s.detections, 30.0, s.camera.intrinsics, std::nullopt};
  Result<AlignmentRecord> rec = align_offline(in);
  ASSERT_TRUE(rec) << rec.status().message();
  const Errors e = evaluate(s, *rec);
  std::printf("  simultaneous: temporal median %.1f ms (p95 %.1f), spatial mean %.2f px (median %.2f), camera %.3f deg, %zu rounds\n",
              e.temporal_median_ms, e.temporal_p95_ms, e.spatial_mean_px, e.spatial_median_px,
              rotation_error_deg(rec->camera.camera.cam_from_world.rotation, s.camera.cam_from_world.rotation), rec->history.size());
  EXPECT_LT(e.temporal_median_ms, 33.4) << "within one video frame";
  EXPECT_LT(e.spatial_mean_px, 8.5) << "the paper's 8.5 px";
  EXPECT_LT(rotation_error_deg(rec->camera.camera.cam_from_world.rotation, s.camera.cam_from_world.rotation), 1.0);
  EXPECT_NEAR(rec->global.offset_s, 6.0, 0.1) << "the global step only starts the warp";
  ASSERT_EQ(rec->frames.size(), s.detections.frame_index.size());
}

TEST(OfflineAligner, FollowsANonlinearWarp) {
  const Scene s = make_scene(0.8, 5);  // the video performer runs up to 0.8 s ahead and behind
  AlignInput in{&s.mocap, &s.detections, 30.0, s.camera.intrinsics, std::nullopt};
  Result<AlignmentRecord> rec = align_offline(in);
  ASSERT_TRUE(rec) << rec.status().message();
  const Errors e = evaluate(s, *rec);
  std::printf("  warped: temporal median %.1f ms (p95 %.1f), spatial mean %.2f px (median %.2f), %zu rounds\n", e.temporal_median_ms,
              e.temporal_p95_ms, e.spatial_mean_px, e.spatial_median_px, rec->history.size());
  EXPECT_LT(e.temporal_median_ms, 50.0);
  EXPECT_LT(e.spatial_mean_px, 11.4) << "the paper's intra-subject 11.4 px";
}

TEST(OfflineAligner, BadInputStopsWithAClearMessage) {
  Scene s = make_scene(0.0, 7);
  AlignInput in{&s.mocap, &s.detections, 0.0, s.camera.intrinsics, std::nullopt};
  Result<AlignmentRecord> no_rate = align_offline(in);
  ASSERT_FALSE(no_rate);
  EXPECT_NE(no_rate.status().message().find("frame rate"), std::string::npos);
  MocapSequence headless = s.mocap;
  for (int f = 0; f < headless.frame_count; ++f) headless.valid[MocapSequence::at(f, Joint::kHead)] = 0;
  in = {&headless, &s.detections, 30.0, s.camera.intrinsics, std::nullopt};
  Result<AlignmentRecord> r = align_offline(in);
  ASSERT_FALSE(r);
  EXPECT_NE(r.status().message().find("no head"), std::string::npos) << r.status().message();
}

}  // namespace
}  // namespace mvalign
