#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "align/triangulate.hpp"
#include "core/camera.hpp"

namespace mvalign {
namespace {

CameraCalibration make_camera(const Eigen::Vector3d& centre, const Eigen::Vector3d& target, double k1 = -0.1) {
  CameraCalibration c;
  c.intrinsics = {1920, 1080, 1400, 1405, 955, 545, {k1, 0.02, 0.001, -0.0005, 0.0}};
  const Eigen::Vector3d z = (target - centre).normalized();
  const Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ()).normalized();  // image right
  const Eigen::Vector3d y = z.cross(x);                                      // image down
  Eigen::Matrix3d R;
  R.row(0) = x; R.row(1) = y; R.row(2) = z;
  c.cam_from_world = Rigid3::from_matrix(R, -R * centre);
  c.has_pose = true;
  return c;
}

TEST(Camera, Rigid3InverseComposesToIdentity) {
  Rigid3 T = Rigid3::from_matrix(Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix(), {0.5, -2, 3});
  const Eigen::Vector3d p(0.3, 0.2, -1.0);
  EXPECT_LT((T.inverse() * (T * p) - p).norm(), 1e-12);
}

TEST(Camera, ProjectsCentreOfViewToPrincipalPoint) {
  const CameraCalibration c = make_camera({4, 0, 1.5}, {0, 0, 1.5});
  Eigen::Vector2d px;
  ASSERT_TRUE(project(c, {0, 0, 1.5}, &px));
  EXPECT_NEAR(px.x(), 955, 1e-9);
  EXPECT_NEAR(px.y(), 545, 1e-9);
  EXPECT_FALSE(project(c, {8, 0, 1.5}, &px)) << "behind the camera";
  EXPECT_LT((c.centre_in_world() - Eigen::Vector3d(4, 0, 1.5)).norm(), 1e-12);
}

TEST(Camera, UndistortInvertsDistort) {
  const CameraCalibration c = make_camera({4, 0, 1.5}, {0, 0, 1.5}, -0.25);
  for (double x : {-0.5, -0.1, 0.0, 0.3}) {
    for (double y : {-0.3, 0.0, 0.25}) {
      const Eigen::Vector2d xd = distort(c.intrinsics.distortion, {x, y});
      const Eigen::Vector2d px(c.intrinsics.fx_px * xd.x() + c.intrinsics.cx_px, c.intrinsics.fy_px * xd.y() + c.intrinsics.cy_px);
      EXPECT_LT((undistort_to_normalised(c.intrinsics, px) - Eigen::Vector2d(x, y)).norm(), 1e-9);
    }
  }
}

TEST(Triangulate, RecoversPointsFromThreeDistortedViews) {
  const std::vector<CameraCalibration> cams = {make_camera({4, 0, 1.5}, {0, 0, 1}), make_camera({0, 4, 2.0}, {0, 0, 1}),
                                               make_camera({-3, -3, 1.0}, {0, 0, 1})};
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-0.8, 0.8);
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::Vector3d truth(u(rng), u(rng), 1 + u(rng));
    std::vector<Observation2> obs;
    for (const auto& c : cams) {
      Eigen::Vector2d px;
      ASSERT_TRUE(project(c, truth, &px));
      obs.push_back({&c, px, 1.0});
    }
    Eigen::Vector3d got;
    ASSERT_TRUE(triangulate_dlt(obs, &got));
    EXPECT_LT((got - truth).norm(), 1e-6);
  }
  Eigen::Vector3d got;
  std::vector<Observation2> one = {{&cams[0], {1, 1}, 1}};
  EXPECT_FALSE(triangulate_dlt(one, &got));
}

// Sequences of joints from three views, one of which has the wrong joint in some frames (a
// detector's swap): that view is dropped there, the point comes from the two that agree; a joint
// only one view sees is left missing; frames are matched by number, not by row.
TEST(Triangulate, SequencesFromViewsThatDisagreeInPlaces) {
  const std::vector<CameraCalibration> cams = {make_camera({4, 0, 1.5}, {0, 0, 1}), make_camera({0, 4, 2.0}, {0, 0, 1}),
                                               make_camera({-3, -3, 1.0}, {0, 0, 1})};
  const int frames = 20;
  auto truth = [](int f, int j) { return Eigen::Vector3d(0.3 * std::sin(0.2 * f + j), 0.02 * j, 0.2 + 0.1 * j); };
  std::vector<KeypointSequence> views(3);
  for (std::size_t v = 0; v < 3; ++v) {
    KeypointSequence& k = views[v];
    for (int f = 0; f < frames; ++f) {
      if (v == 2 && f == 5) continue;  // view 3 skips frame 5: its rows are not the others'
      k.frame_index.push_back(f);
      k.person_count.push_back(1);
      for (int j = 0; j < kJointCount; ++j) {
        Eigen::Vector2d px;
        ASSERT_TRUE(project(cams[v], truth(f, j), &px));
        if (v == 0 && f % 4 == 0 && j == 0) {
          ASSERT_TRUE(project(cams[v], truth(f, 5), &px));  // the wrong joint
        }
        const bool seen = !(j == kJointCount - 1 && v > 0);                                  // the last joint: view 1 only
        k.keypoints.push_back({static_cast<float>(px.x()), static_cast<float>(px.y()), seen ? 0.9f : 0.0f});
      }
    }
  }
  Result<MocapSequence> m = triangulate_views({&views[0], &views[1], &views[2]}, {&cams[0], &cams[1], &cams[2]}, 30);
  ASSERT_TRUE(m) << m.status().message();
  ASSERT_EQ(m->frame_count, frames);
  EXPECT_DOUBLE_EQ(m->rate_hz, 30);
  for (int f = 0; f < frames; ++f)
    for (int j = 0; j < kJointCount - 1; ++j) {
      ASSERT_TRUE(m->has(f, joint_at(j))) << "frame " << f << " joint " << j;
      EXPECT_LT((m->pos(f, joint_at(j)) - truth(f, j)).norm(), 1e-3) << "frame " << f << " joint " << j;
    }
  for (int f = 0; f < frames; ++f) EXPECT_FALSE(m->has(f, joint_at(kJointCount - 1))) << "one view is not enough";
  EXPECT_FALSE(triangulate_views({&views[0]}, {&cams[0]}, 30)) << "one view";
  EXPECT_FALSE(triangulate_views({&views[0], &views[1]}, {&cams[0], &cams[1]}, 0)) << "no rate";
}

}  // namespace
}  // namespace mvalign
