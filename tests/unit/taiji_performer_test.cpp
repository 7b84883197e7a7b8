#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "sim/performer/taiji_performer.hpp"

namespace mvalign {
namespace {

using sim::Mistake;

double bone(const MocapSequence& m, int f, Joint a, Joint b) { return (m.pos(f, a) - m.pos(f, b)).norm(); }

TEST(TaijiScore, HasTheTwentyFourFormsWithTheirRepetitions) {
  const std::vector<sim::Phase> score = sim::taiji24_score();
  std::set<int> forms;
  std::set<int> cloud_hands;
  double seconds = 0;
  for (std::size_t i = 0; i < score.size(); ++i) {
    forms.insert(score[i].form);
    if (score[i].form == 10) cloud_hands.insert(score[i].repetition);
    EXPECT_EQ(score[i].key, static_cast<int>(i));
    seconds += score[i].seconds;
  }
  EXPECT_EQ(forms.size(), 24u);
  EXPECT_EQ(cloud_hands.size(), 3u);
  EXPECT_GT(seconds, 270);
  EXPECT_LT(seconds, 360);
  EXPECT_EQ(sim::taiji24_forms().size(), 24u);
}

TEST(TaijiScore, MistakesAddOrRemoveOneRepetition) {
  const auto canonical = sim::taiji24_score();
  const auto count = [](const std::vector<sim::Phase>& s, int form) {
    return std::count_if(s.begin(), s.end(), [form](const sim::Phase& p) { return p.form == form; });
  };
  const auto repeated = sim::with_mistake(canonical, Mistake::kRepeat, 10);
  const auto skipped = sim::with_mistake(canonical, Mistake::kSkip, 10);
  EXPECT_EQ(count(repeated, 10), count(canonical, 10) * 4 / 3);
  EXPECT_EQ(count(skipped, 10), count(canonical, 10) * 2 / 3);
  EXPECT_EQ(std::count_if(repeated.begin(), repeated.end(), [](const sim::Phase& p) { return p.key < 0; }), count(canonical, 10) / 3);
  EXPECT_EQ(sim::with_mistake(canonical, Mistake::kSkip, 1).size(), canonical.size()) << "a form done once cannot be skipped";
}

TEST(TaijiPerformer, FiveMinutesOfSlowRigidMotionWithAFootAlwaysDown) {
  sim::TaijiOptions o;
  Result<sim::Performance> p = sim::perform_taiji(o);
  ASSERT_TRUE(p) << p.status().message();
  const MocapSequence& m = p->mocap;
  EXPECT_NEAR(m.duration_s(), 304, 15);
  const sim::BodyShape body;
  const std::pair<Joint, Joint> rigid[] = {{Joint::kRHip, Joint::kRKnee}, {Joint::kLKnee, Joint::kLAnkle},
                                           {Joint::kRShoulder, Joint::kRElbow}, {Joint::kLElbow, Joint::kLWrist},
                                           {Joint::kRHip, Joint::kLHip}, {Joint::kNeck, Joint::kHead}};
  double max_speed = 0, max_min_ankle = 0, max_reach = 0;
  Eigen::AlignedBox2d floor;
  for (int f = 0; f < m.frame_count; ++f) {
    for (const auto& [a, b] : rigid) ASSERT_NEAR(bone(m, f, a, b), bone(m, 0, a, b), 1e-6) << "frame " << f;
    const double lowest = std::min(m.pos(f, Joint::kLAnkle).z(), m.pos(f, Joint::kRAnkle).z());
    max_min_ankle = std::max(max_min_ankle, lowest - body.ankle_height_m());
    EXPECT_GT(m.pos(f, Joint::kHead).z(), m.pos(f, Joint::kNeck).z());
    floor.extend(m.pos(f, Joint::kNeck).head<2>());
    for (int j = 0; j < kJointCount && f > 0; ++j)
      max_speed = std::max(max_speed, (m.pos(f, joint_at(j)) - m.pos(f - 1, joint_at(j))).norm() * m.rate_hz);
    max_reach = std::max(max_reach, m.pos(f, Joint::kRAnkle).z() - body.ankle_height_m());
  }
  EXPECT_LT(max_min_ankle, 1e-9) << "one foot is always on the floor";
  EXPECT_LT(max_speed, 2.5) << "slow continuous motion [m/s]";
  EXPECT_GT(max_reach, 0.3) << "the right heel kick lifts the foot";
  EXPECT_LT(floor.sizes().maxCoeff(), 4.0) << "the routine stays on a few metres of floor";
  EXPECT_GT(floor.sizes().maxCoeff(), 1.0) << "and travels";
}

TEST(TaijiPerformer, BeginnersMoveLessAndOtherBodiesDiffer) {
  sim::TaijiOptions master, beginner;
  beginner.amplitude = 0.6;
  beginner.body.stature_m = 1.58;
  beginner.seed = 9;
  const sim::Performance a = *sim::perform_taiji(master), b = *sim::perform_taiji(beginner);
  auto lowest_hip = [](const MocapSequence& m) {
    double z = 1e9;
    for (int f = 0; f < m.frame_count; ++f) z = std::min(z, m.pos(f, Joint::kRHip).z());
    return z;
  };
  auto highest_foot = [](const MocapSequence& m) {
    double z = 0;
    for (int f = 0; f < m.frame_count; ++f) z = std::max({z, m.pos(f, Joint::kRAnkle).z(), m.pos(f, Joint::kLAnkle).z()});
    return z;
  };
  const double a_hip_drop = a.mocap.pos(0, Joint::kRHip).z() - lowest_hip(a.mocap);
  const double b_hip_drop = b.mocap.pos(0, Joint::kRHip).z() - lowest_hip(b.mocap);
  EXPECT_GT(a_hip_drop, b_hip_drop * 1.3) << "the master sinks lower (snake creeps down)";
  EXPECT_GT(highest_foot(a.mocap), highest_foot(b.mocap) * 1.3) << "and kicks higher";
  EXPECT_LT(bone(b.mocap, 0, Joint::kRHip, Joint::kRKnee), bone(a.mocap, 0, Joint::kRHip, Joint::kRKnee));
}

TEST(TaijiPerformer, MatchingTimeIsTheWarpBetweenTakes) {
  sim::TaijiOptions a, b;
  b.seed = 5;
  b.tempo = 1.1;
  const sim::Performance pa = *sim::perform_taiji(a), pb = *sim::perform_taiji(b);
  // Identity on itself; monotonic and end to end between takes.
  for (double t = 0; t < pa.mocap.duration_s(); t += 3.7) EXPECT_NEAR(sim::matching_time(pa, t, pa), t, 1e-9);
  double last = -1e9;
  for (double t = 0; t < pb.mocap.duration_s(); t += 0.1) {
    const double ta = sim::matching_time(pb, t, pa);
    EXPECT_GE(ta, last);
    last = ta;
  }
  EXPECT_NEAR(sim::matching_time(pb, pb.phase_start_s.back(), pa), pa.phase_start_s.back(), 1e-9);
  // Corresponding moments have corresponding poses: the wrists' height matches far better at the
  // matched time than at the same clock time.
  double matched = 0, unmatched = 0;
  int n = 0;
  for (double t = 30; t < pb.mocap.duration_s() - 5; t += 1.0, ++n) {
    const int fb = static_cast<int>(t * 100), fa = static_cast<int>(sim::matching_time(pb, t, pa) * 100);
    ASSERT_LT(fa, pa.mocap.frame_count);
    const double hb = pb.mocap.pos(fb, Joint::kRWrist).z();
    matched += std::abs(hb - pa.mocap.pos(fa, Joint::kRWrist).z());
    unmatched += std::abs(hb - pa.mocap.pos(fb, Joint::kRWrist).z());
  }
  EXPECT_LT(matched / n, 0.05) << "[m]";
  EXPECT_GT(unmatched, 2 * matched);
}

TEST(TaijiPerformer, AnExtraRepetitionIsACliffInTheWarp) {
  sim::TaijiOptions video, mocap;
  mocap.mistake = Mistake::kRepeat;  // four cloud hands (paper Fig. 6)
  const sim::Performance pv = *sim::perform_taiji(video), pm = *sim::perform_taiji(mocap);
  double biggest_jump = 0;
  for (double t = 0; t + 0.1 < pv.mocap.duration_s(); t += 0.1)
    biggest_jump = std::max(biggest_jump, sim::matching_time(pv, t + 0.1, pm) - sim::matching_time(pv, t, pm));
  EXPECT_GT(biggest_jump, 5.0) << "one repetition of cloud hands lasts seconds [s]";
  // And the other way round: the video performer's extra repetition holds the mocap still.
  double longest_hold = 0, held = 0;
  for (double t = 0; t + 0.1 < pm.mocap.duration_s(); t += 0.1) {
    const bool still = sim::matching_time(pm, t + 0.1, pv) == sim::matching_time(pm, t, pv);
    held = still ? held + 0.1 : 0;
    longest_hold = std::max(longest_hold, held);
  }
  EXPECT_GT(longest_hold, 5.0);
}

// A long session: the routine three times, walking back to the start between. Each repetition
// starts where the first did, the floor used stays that of one routine, a foot stays down and the
// motion slow throughout, and repetition r of one take matches repetition r of another.
TEST(TaijiPerformer, RepeatsTheRoutineWalkingBackToTheStart) {
  sim::TaijiOptions a;  // five minutes a routine, as it is meant to be performed
  a.repetitions = 3;
  const sim::Performance pa = *sim::perform_taiji(a);
  const MocapSequence& m = pa.mocap;
  sim::TaijiOptions once = a;
  once.repetitions = 1;
  const double single_s = sim::perform_taiji(once)->mocap.duration_s();
  EXPECT_GT(m.duration_s(), 3 * single_s - 15);
  EXPECT_LT(m.duration_s(), 3 * single_s + 3 * 20) << "a walk back takes seconds, not minutes";
  const sim::BodyShape body;
  Eigen::AlignedBox2d floor;
  double max_speed = 0, max_min_ankle = 0;
  for (int f = 0; f < m.frame_count; ++f) {
    floor.extend(m.pos(f, Joint::kNeck).head<2>());
    max_min_ankle = std::max(max_min_ankle, std::min(m.pos(f, Joint::kLAnkle).z(), m.pos(f, Joint::kRAnkle).z()) - body.ankle_height_m());
    for (int j = 0; j < kJointCount && f > 0; ++j)
      max_speed = std::max(max_speed, (m.pos(f, joint_at(j)) - m.pos(f - 1, joint_at(j))).norm() * m.rate_hz);
  }
  EXPECT_LT(floor.sizes().maxCoeff(), 4.0);
  EXPECT_LT(max_min_ankle, 1e-9);
  EXPECT_LT(max_speed, 2.5);
  int starts = 0;
  for (std::size_t k = 0; k < pa.score.size(); ++k) {
    if (pa.score[k].key % sim::kRepetitionKeys != 0) continue;
    const int f = static_cast<int>(pa.phase_start_s[k] * m.rate_hz);
    for (Joint j : {Joint::kLAnkle, Joint::kRAnkle, Joint::kNeck})
      EXPECT_LT((m.pos(f, j) - m.pos(0, j)).head<2>().norm(), 0.15) << "repetition " << starts << " starts at the start";
    ++starts;
  }
  EXPECT_EQ(starts, 3);
  sim::TaijiOptions b = a;
  b.seed = 5;
  b.tempo = 1.1;
  const sim::Performance pb = *sim::perform_taiji(b);
  double last = -1e9;
  for (double t = 0; t < pb.mocap.duration_s(); t += 0.1) {
    const double ta = sim::matching_time(pb, t, pa);
    ASSERT_GE(ta, last);
    last = ta;
  }
  for (std::size_t k = 0; k < pb.score.size(); ++k)
    if (pb.score[k].key == 2 * sim::kRepetitionKeys + 100) {
      const auto in_a = std::find_if(pa.score.begin(), pa.score.end(), [](const sim::Phase& p) { return p.key == 2 * sim::kRepetitionKeys + 100; });
      EXPECT_NEAR(sim::matching_time(pb, pb.phase_start_s[k], pa), pa.phase_start_s[static_cast<std::size_t>(in_a - pa.score.begin())], 1e-9);
    }
}

TEST(TaijiPerformer, RejectsBadOptions) {
  sim::TaijiOptions o;
  o.amplitude = 0;
  EXPECT_FALSE(sim::perform_taiji(o));
  o = {};
  o.body.leg_ratio = 2;
  EXPECT_FALSE(sim::perform_taiji(o));
}

}  // namespace
}  // namespace mvalign
