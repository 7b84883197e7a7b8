#include <gtest/gtest.h>

#include <cstdio>
#include <random>

#include "align/spatial/camera_pose.hpp"
#include "align/spatial/clamped_cost.hpp"
#include "app/sample_session.hpp"

namespace mvalign {
namespace {

CameraCalibration true_camera(double azimuth_deg) {
  CameraCalibration c;
  c.intrinsics = {1280, 720, 1000, 1000, 640, 360, {-0.05, 0.01, 0, 0, 0}};
  const Correspondence centre{{0, 0, 1.0}, Eigen::Vector2d::Zero(), 1};
  const double az = azimuth_deg * M_PI / 180;
  // Built like poses_around's cameras, then tilted and rolled a little so no start is exact.
  const Rigid3 base = poses_around({centre}, {4.5}, 1, 1.3)[0];
  const Eigen::Matrix3d spin = Eigen::AngleAxisd(az, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Matrix3d tilt = (Eigen::AngleAxisd(0.06, Eigen::Vector3d::UnitX()) * Eigen::AngleAxisd(0.03, Eigen::Vector3d::UnitZ())).toRotationMatrix();
  const Eigen::Matrix3d R = tilt * base.rotation.toRotationMatrix() * spin.transpose();
  const Eigen::Vector3d centre_w = spin * base.inverse().translation;
  c.cam_from_world = Rigid3::from_matrix(R, -R * centre_w);
  c.has_pose = true;
  return c;
}

struct Scene {
  std::vector<Correspondence> corr;
  CameraCalibration camera;
};

// 20 frames of the sample performer, each moved about the floor and turned, seen by the camera;
// detections with 3 px noise, `outlier_fraction` replaced by random pixels, and left/right
// swapped in a fifth of the frames.
Scene make_scene(std::uint32_t seed, double outlier_fraction) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0, 1);
  std::uniform_real_distribution<double> u(0, 1);
  const MocapSequence perf = app::sample_performance(10.0, 100.0);
  Scene s;
  s.camera = true_camera(360 * u(rng));
  for (int k = 0; k < 20; ++k) {
    const int f = k * perf.frame_count / 20;
    const Eigen::Matrix3d turn = Eigen::AngleAxisd(2 * M_PI * u(rng), Eigen::Vector3d::UnitZ()).toRotationMatrix();
    const Eigen::Vector3d shift(1.2 * (u(rng) - 0.5), 1.2 * (u(rng) - 0.5), 0);
    const bool swap = u(rng) < 0.2;
    for (int j = 0; j < kJointCount; ++j) {
      const Eigen::Vector3d P = turn * perf.pos(f, joint_at(j)) + shift;
      const Joint seen = swap ? mirror(joint_at(j)) : joint_at(j);
      Eigen::Vector2d px;
      if (!project(s.camera, turn * perf.pos(f, seen) + shift, &px)) continue;
      px += 3.0 * Eigen::Vector2d(g(rng), g(rng));
      if (u(rng) < outlier_fraction) px = Eigen::Vector2d(1280 * u(rng), 720 * u(rng));
      s.corr.push_back({P, px, 1.0});
    }
  }
  return s;
}

bool success(const CameraCalibration& est, const CameraCalibration& truth) {
  return rotation_error_deg(est.cam_from_world.rotation, truth.cam_from_world.rotation) < 1.0 &&
         (est.centre_in_world() - truth.centre_in_world()).norm() < 0.05;
}

TEST(CameraPose, McmcRecoversThePoseWithoutOutliers) {
  const Scene s = make_scene(1, 0.0);
  McmcCameraOptions o;
  Result<CameraPoseEstimate> r = estimate_camera_mcmc(s.corr, s.camera.intrinsics, poses_around(s.corr, {3, 5, 7}, 8, 1.5), o);
  ASSERT_TRUE(r) << r.status().message();
  EXPECT_LT(rotation_error_deg(r->camera.cam_from_world.rotation, s.camera.cam_from_world.rotation), 0.5);
  EXPECT_LT((r->camera.centre_in_world() - s.camera.centre_in_world()).norm(), 0.03);
  EXPECT_GT(r->inlier_fraction, 0.7) << "a fifth of the frames are swapped";
  EXPECT_GT(r->rotation_sd_deg, 0);
}

// The paper's claim and the test: MCMC succeeds where EPnP fails under 30% outliers and
// left/right swaps. Rates over seeded trials (printed; asserted with margin).
TEST(CameraPose, McmcBeatsEpnpUnderOutliersAndSwaps) {
  constexpr int kTrials = 10;
  int mcmc_ok = 0, epnp_ok = 0, ransac_ok = 0;
  for (int t = 0; t < kTrials; ++t) {
    const Scene s = make_scene(100 + static_cast<std::uint32_t>(t), 0.30);
    McmcCameraOptions o;
    o.seed = static_cast<std::uint32_t>(t) + 1;
    o.iterations = 2000;
    Result<CameraPoseEstimate> r = estimate_camera_mcmc(s.corr, s.camera.intrinsics, poses_around(s.corr, {3, 5, 7}, 8, 1.5), o);
    ASSERT_TRUE(r) << r.status().message();
    mcmc_ok += success(r->camera, s.camera);
    Result<CameraCalibration> e = estimate_camera_pnp(s.corr, s.camera.intrinsics, PnpMethod::kEpnp);
    epnp_ok += e && success(*e, s.camera);
    Result<CameraCalibration> rs = estimate_camera_pnp(s.corr, s.camera.intrinsics, PnpMethod::kRansac);
    ransac_ok += rs && success(*rs, s.camera);
  }
  std::printf("  success (rotation < 1 deg, centre < 5 cm) over %d trials: MCMC %d, EPnP %d, RANSAC-EPnP %d\n", kTrials, mcmc_ok,
              epnp_ok, ransac_ok);
  EXPECT_GE(mcmc_ok, kTrials - 1);
  EXPECT_LE(epnp_ok, kTrials / 2);
}

TEST(CameraPose, EstimatesFocalLengthWhenAsked) {
  Scene s = make_scene(7, 0.1);
  Intrinsics guess = s.camera.intrinsics;
  guess.fx_px = guess.fy_px = 800;  // truth 1000
  McmcCameraOptions o;
  o.estimate_focal = true;
  o.iterations = 4000;
  Result<CameraPoseEstimate> r = estimate_camera_mcmc(s.corr, guess, poses_around(s.corr, {3, 5, 7}, 8, 1.5), o);
  ASSERT_TRUE(r) << r.status().message();
  // The focal length trades against the distance to the body: the chain ends 1.6 % off with GCC
  // -O2, 3.4 % with clang -O1 (the sanitizer build), same seed.
  std::printf("  focal %.1f px (truth 1000)\n", r->camera.intrinsics.fx_px);
  EXPECT_NEAR(r->camera.intrinsics.fx_px, 1000, 50);
  EXPECT_LT(rotation_error_deg(r->camera.cam_from_world.rotation, s.camera.cam_from_world.rotation), 1.5);
}

TEST(CameraPose, RejectsTooFewPoints) {
  std::vector<Correspondence> few(3);
  Result<CameraPoseEstimate> r = estimate_camera_mcmc(few, true_camera(0).intrinsics, {Rigid3()});
  ASSERT_FALSE(r);
  EXPECT_NE(r.status().message().find("at least 6"), std::string::npos);
}

TEST(ClampedCost, IsTheWeightedSumOfClampedDistancesPointByPoint) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  const CameraCalibration cam = true_camera(30);
  std::vector<Correspondence> corr;
  for (int i = 0; i < 257; ++i) {  // odd: the vectorised passes' tail
    Correspondence k;
    k.point_in_world = {1.5 * u(rng), 1.5 * u(rng), 1 + u(rng)};
    Eigen::Vector2d px;
    if (!project(cam, k.point_in_world, &px)) px = {640, 360};
    k.pixel = px + Eigen::Vector2d(60 * u(rng), 60 * u(rng));  // some beyond a 50 px clamp
    k.weight = 0.5 + 0.5 * u(rng);
    corr.push_back(k);
  }
  corr[3].point_in_world = cam.centre_in_world() - 2 * (cam.cam_from_world.rotation.inverse() * Eigen::Vector3d::UnitZ());  // behind
  const Eigen::Matrix3d R = cam.cam_from_world.rotation.toRotationMatrix();
  for (double focal_scale : {1.0, 1.1}) {
    CameraCalibration scaled = cam;
    scaled.intrinsics.fx_px *= focal_scale;
    scaled.intrinsics.fy_px *= focal_scale;
    double expected = 0;
    for (const Correspondence& k : corr) {
      Eigen::Vector2d px;
      expected += k.weight * (project(scaled, k.point_in_world, &px) ? std::min((px - k.pixel).norm(), 50.0) : 50.0);
    }
    EXPECT_NEAR(ClampedCost(corr, cam.intrinsics)(R, cam.centre_in_world(), focal_scale, 50.0), expected, 1e-9 * expected) << focal_scale;
  }
}

}  // namespace
}  // namespace mvalign
