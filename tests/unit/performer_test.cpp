#include <gtest/gtest.h>

#include <cmath>

#include "sim/performer/procedural_performer.hpp"

namespace mvalign {
namespace {

TEST(ProceduralPerformer, HumanProportionsAndRigidBones) {
  sim::PerformerOptions o;
  o.duration_s = 30;
  Result<MocapSequence> m = sim::synthesize_performance(o);
  ASSERT_TRUE(m) << m.status().message();
  EXPECT_EQ(m->frame_count, 3000);
  const std::pair<Joint, Joint> rigid[] = {{Joint::kRHip, Joint::kRKnee}, {Joint::kRKnee, Joint::kRAnkle},
                                           {Joint::kLShoulder, Joint::kLElbow}, {Joint::kLElbow, Joint::kLWrist}};
  for (const auto& [a, b] : rigid) {
    const double l0 = (m->pos(0, a) - m->pos(0, b)).norm();
    for (int f = 0; f < m->frame_count; f += 7) EXPECT_NEAR((m->pos(f, a) - m->pos(f, b)).norm(), l0, 1e-9);
  }
  for (int f = 0; f < m->frame_count; f += 11) {
    // One foot always on the floor; the head above everything; the right side on the right.
    const double lowest = std::min(m->pos(f, Joint::kLAnkle).z(), m->pos(f, Joint::kRAnkle).z());
    EXPECT_NEAR(lowest, 0.08, 1e-9);
    EXPECT_GT(m->pos(f, Joint::kHead).z(), m->pos(f, Joint::kNeck).z());
    const Eigen::Vector3d across = m->pos(f, Joint::kRHip) - m->pos(f, Joint::kLHip);
    const Eigen::Vector3d forward = (m->pos(f, Joint::kRKnee) + m->pos(f, Joint::kLKnee) - m->pos(f, Joint::kRHip) - m->pos(f, Joint::kLHip));
    EXPECT_GT(forward.cross(Eigen::Vector3d::UnitZ()).dot(across), 0) << "right = forward x up";
  }
  const double stature = m->pos(0, Joint::kHead).z();
  EXPECT_GT(stature, 1.45);
  EXPECT_LT(stature, 1.70);
}

TEST(ProceduralPerformer, SeedsDifferAndOptionsAreChecked) {
  sim::PerformerOptions a, b;
  a.duration_s = b.duration_s = 5;
  b.seed = 2;
  Result<MocapSequence> ma = sim::synthesize_performance(a), mb = sim::synthesize_performance(b);
  ASSERT_TRUE(ma && mb);
  EXPECT_GT((ma->pos(100, Joint::kRWrist) - mb->pos(100, Joint::kRWrist)).norm(), 0.01);
  sim::PerformerOptions bad;
  bad.stature_m = 4;
  EXPECT_FALSE(sim::synthesize_performance(bad));
}

}  // namespace
}  // namespace mvalign
