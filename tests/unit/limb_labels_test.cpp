#include <gtest/gtest.h>

#include <random>

#include "align/pipeline/limb_labels.hpp"

namespace mvalign {
namespace {

using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// A standing figure seen from the front [px]: its right side on the image's left.
std::array<Eigen::Vector2d, kJointCount> figure(double sway_px) {
  std::array<Eigen::Vector2d, kJointCount> p;
  auto at = [&](Joint j, double x, double y) { p[static_cast<std::size_t>(index(j))] = Eigen::Vector2d(x + sway_px, y); };
  at(Joint::kHead, 960, 300);
  at(Joint::kNeck, 960, 380);
  at(Joint::kRShoulder, 900, 400);
  at(Joint::kLShoulder, 1020, 400);
  at(Joint::kRElbow, 870, 500);
  at(Joint::kLElbow, 1050, 500);
  at(Joint::kRWrist, 860, 600);
  at(Joint::kLWrist, 1060, 600);
  at(Joint::kRHip, 925, 620);
  at(Joint::kLHip, 995, 620);
  at(Joint::kRKnee, 915, 760);
  at(Joint::kLKnee, 1005, 760);
  at(Joint::kRAnkle, 910, 900);
  at(Joint::kLAnkle, 1010, 900);
  return p;
}

// Frames of the figure as projected, and as a detector saw them: 25 px to the right (the
// frame's offset), a few px of noise, the legs labelled the other way round in rows 10-29 and
// the arms in rows 40-44.
struct Scene {
  RowMatrix projected;
  KeypointSequence detected;
};
Scene swapped_scene(int rows) {
  Scene s;
  s.projected.resize(rows, 2 * kJointCount);
  s.detected.frame_index.resize(static_cast<std::size_t>(rows));
  s.detected.keypoints.resize(static_cast<std::size_t>(rows) * kJointCount);
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0, 4);
  for (int r = 0; r < rows; ++r) {
    const auto p = figure(2.0 * r);
    s.detected.frame_index[static_cast<std::size_t>(r)] = r;
    for (int j = 0; j < kJointCount; ++j) {
      s.projected.row(r).segment<2>(2 * j) = p[static_cast<std::size_t>(j)].transpose();
      Joint seen_as = joint_at(j);
      const bool leg = seen_as == Joint::kRKnee || seen_as == Joint::kLKnee || seen_as == Joint::kRAnkle || seen_as == Joint::kLAnkle;
      const bool arm = seen_as == Joint::kRElbow || seen_as == Joint::kLElbow || seen_as == Joint::kRWrist || seen_as == Joint::kLWrist;
      if ((leg && r >= 10 && r < 30) || (arm && r >= 40 && r < 45)) seen_as = mirror(seen_as);
      Keypoint2& k = s.detected.keypoints[KeypointSequence::at(r, seen_as)];
      k.x_px = static_cast<float>(p[static_cast<std::size_t>(j)].x() + 25 + noise(rng));
      k.y_px = static_cast<float>(p[static_cast<std::size_t>(j)].y() + noise(rng));
      k.confidence = 0.9f;
    }
  }
  return s;
}

TEST(LimbLabels, SwappedLegsAndArmsAreLabelledAsTheProjectionHasThem) {
  Scene s = swapped_scene(60);
  EXPECT_EQ(match_limb_labels(&s.detected, s.projected), 20 + 5) << "20 rows of legs, 5 of arms";
  for (int r = 0; r < 60; ++r)
    for (int j = 0; j < kJointCount; ++j) {
      const Keypoint2& k = s.detected.keypoints[KeypointSequence::at(r, joint_at(j))];
      EXPECT_NEAR(k.x_px - 25, s.projected(r, 2 * j), 20) << "row " << r << " joint " << j;
    }
  EXPECT_EQ(match_limb_labels(&s.detected, s.projected), 0) << "labelled right, nothing more to swap";
}

TEST(LimbLabels, LimbsThatFitEitherWayKeepTheirLabels) {
  // Legs crossed in the image (both knees and both ankles at the same place): either labelling
  // fits as well, and the detector's stands.
  Scene s = swapped_scene(11);  // row 10: the legs labelled the other way round
  for (Joint j : {Joint::kLKnee, Joint::kLAnkle}) s.projected.row(10).segment<2>(2 * index(j)) = s.projected.row(10).segment<2>(2 * index(mirror(j)));
  const float right_knee_x = s.detected.keypoints[KeypointSequence::at(10, Joint::kRKnee)].x_px;
  EXPECT_EQ(match_limb_labels(&s.detected, s.projected), 0);
  EXPECT_EQ(s.detected.keypoints[KeypointSequence::at(10, Joint::kRKnee)].x_px, right_knee_x);
  // A limb with a side undetected, or too few joints for the frame's offset: nothing to compare.
  Scene partial = swapped_scene(30);
  for (int r = 10; r < 30; ++r) partial.detected.keypoints[KeypointSequence::at(r, Joint::kLAnkle)].confidence = 0.1f;
  EXPECT_EQ(match_limb_labels(&partial.detected, partial.projected), 0);
  // A mirrored labelling that fits better, but not by the margin: kept.
  LimbLabelOptions strict;
  strict.swap_ratio = 0.01;
  Scene noisy = swapped_scene(30);
  EXPECT_EQ(match_limb_labels(&noisy.detected, noisy.projected, strict), 0);
}

}  // namespace
}  // namespace mvalign
