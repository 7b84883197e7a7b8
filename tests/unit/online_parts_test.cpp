// The live aligner's parts on their own: the mocap buffer, the loss monitor, the commit ledger,
// the window schedule and acquisition queue, the camera tracker.
#include <gtest/gtest.h>

#include <cmath>

#include "align/online/acquire_queue.hpp"
#include "align/online/camera_tracker.hpp"
#include "align/online/commit_ledger.hpp"
#include "align/online/loss_monitor.hpp"
#include "align/online/mocap_buffer.hpp"
#include "align/online/window_schedule.hpp"
#include "sim/camera/observe.hpp"

namespace mvalign {
namespace {

MocapFrame mocap_frame(std::int64_t number, double x) {
  MocapFrame f;
  f.frame_number = number;
  f.rate_hz = 100;
  for (auto& p : f.joint_in_world_m) p = Eigen::Vector3f(static_cast<float>(x), 0, 1);
  return f;
}

TEST(MocapBuffer, FillsShortGapsRestartsAfterSilenceAndStaysBounded) {
  MocapBuffer b(20);  // keep 20 s
  b.feed(mocap_frame(1000, 0.0));
  b.feed(mocap_frame(1004, 0.4));  // three frames dropped
  const MocapSequence& m = b.sequence();
  ASSERT_EQ(m.frame_count, 5);
  EXPECT_DOUBLE_EQ(m.start_time_s, 10.0);
  EXPECT_TRUE(m.has(2, Joint::kHead));
  EXPECT_NEAR(m.pos(2, Joint::kHead).x(), 0.2, 1e-6) << "interpolated across the drop";
  EXPECT_EQ(b.end_number(), 1005);
  EXPECT_EQ(b.frames_before(1003), 3);
  EXPECT_NEAR(b.frame_of(10.02), 2.0, 1e-9);
  b.feed(mocap_frame(1004 + 2000, 1.0));  // 20 s of silence: start again there
  EXPECT_EQ(b.sequence().frame_count, 1);
  EXPECT_DOUBLE_EQ(b.sequence().start_time_s, 30.04);
  for (std::int64_t n = 3005; n < 3005 + 4000; ++n) b.feed(mocap_frame(n, 0.0));
  EXPECT_LE(b.sequence().frame_count, 3000) << "at most keep_s + 10 s";
  EXPECT_EQ(b.end_number(), 3005 + 4000);
  MocapSequence reference = b.sequence();
  b.set_reference(reference);
  b.feed(mocap_frame(9000, 5.0));
  b.clear();
  EXPECT_TRUE(b.fixed());
  EXPECT_EQ(b.sequence().frame_count, reference.frame_count) << "a reference ignores live frames and stays";
}

TEST(LossMonitor, ALevelFarAboveTheAcquiredOneIsALoss) {
  LossMonitor m({3.0, 15, 30});  // 5 s window = 150 frames
  std::int64_t frame = 0;
  for (; frame < 300; ++frame) m.watch(5.0, frame);
  EXPECT_FALSE(m.lost_since());
  for (; frame < 400; ++frame) m.watch(frame % 2 ? -1.0 : 14.0, frame);  // above 3 x 5 px, below the 15 px floor
  EXPECT_FALSE(m.lost_since()) << "the floor holds";
  for (; frame < 700; ++frame) m.watch(40.0, frame);
  ASSERT_TRUE(m.lost_since());
  EXPECT_GE(*m.lost_since(), 390);
  EXPECT_LT(*m.lost_since(), 560) << "where the median crossed";
  m.restart();
  EXPECT_FALSE(m.lost_since());
  for (; frame < 1000; ++frame) m.watch(40.0, frame);
  EXPECT_TRUE(m.lost_since()) << "restart keeps the level: a poor reacquisition is noticed";
  m.reset();
  for (; frame < 1300; ++frame) m.watch(40.0, frame);
  EXPECT_FALSE(m.lost_since()) << "after a reset the level is taken afresh";
}

TEST(CommitLedger, CommitsMonotoneFillsGapsAndPublishesSmoothedInOrder) {
  CommitLedger l({60, 0.5, 0.1, 30});  // smoothing +- 15 frames
  EXPECT_EQ(l.smoothing_half(), 15);
  EXPECT_EQ(l.commit_lag(), 45);
  l.start(100);
  for (int i = 0; i < 200; ++i) l.add_row();
  for (std::int64_t f = 100; f < 300; ++f)
    if (f % 10) l.set_warp_s(f, 2.0 + (f - 100) / 30.0);  // every 10th frame not estimated
  l.set_warp_s(150, 0.0);  // a stray estimate back in time
  const LinearWarpLock unlocked;
  l.commit_until(199, unlocked, -1.0);
  EXPECT_EQ(l.committed_until(), 200);
  EXPECT_DOUBLE_EQ(l.warp_s(100), -1.0) << "no estimate and nothing before: the fallback";
  EXPECT_NEAR(l.warp_s(110), l.warp_s(109) + 1.0 / 30, 1e-12) << "a frame after the one before";
  EXPECT_DOUBLE_EQ(l.warp_s(150), l.warp_s(149)) << "never back in time";
  std::vector<std::int64_t> frames;
  std::vector<double> times;
  l.publish(false, [&](std::int64_t f, double t) { frames.push_back(f), times.push_back(t); });
  ASSERT_EQ(frames.size(), 100u - 15u) << "a frame goes out once its smoothing span is committed";
  EXPECT_EQ(frames.front(), 100);
  for (std::size_t i = 1; i < times.size(); ++i) EXPECT_GE(times[i], times[i - 1]);
  EXPECT_NEAR(times[50], 2.0 + 50 / 30.0, 0.02) << "the line through the committed warp";
  l.publish(true, [&](std::int64_t f, double) { frames.push_back(f); });
  EXPECT_EQ(frames.back(), 199);
  l.start_warp_at_next_commit();
  EXPECT_EQ(l.warp_from(), 200);
  l.drop_front(50);
  EXPECT_EQ(l.first(), 150);
  EXPECT_TRUE(l.holds(299));
  EXPECT_FALSE(l.holds(149));
}

TEST(WindowScheduleAndAcquireQueue, OneStepInFlightAndStaleAnswersDropped) {
  WindowSchedule w(5);
  w.start_at(100);
  EXPECT_EQ(w.next(), 105);
  EXPECT_EQ(w.hand_out(), 105);
  EXPECT_TRUE(w.out());
  w.redo();
  EXPECT_EQ(w.next(), 105) << "prepared again, unchanged";
  w.done();
  EXPECT_FALSE(w.out());

  AcquireQueue q;
  AcquireJob a;
  a.at = 600;
  a.epoch = 3;
  q.push(a);
  ASSERT_TRUE(q.hand_out());
  EXPECT_FALSE(q.hand_out()) << "handed out once";
  EXPECT_FALSE(q.take({2, 600, std::nullopt}, 3)) << "another epoch's answer";
  EXPECT_FALSE(q.take({3, 601, std::nullopt}, 3)) << "another job's answer";
  ASSERT_TRUE(q.take({3, 600, std::nullopt}, 3));
  EXPECT_TRUE(q.empty());
  EXPECT_FALSE(q.handed());
}

TEST(CameraTracker, RefreshesOnScheduleHoldsUntilDueAndRelocalisesAfterTwoHighResiduals) {
  const CameraCalibration truth = sim::look_at({1280, 720, 1000, 1000, 640, 360, {}}, {1.5, -5.0, 1.3}, {0, 0, 0.9});
  // Committed frames: a few points seen through `camera` (the one the video has).
  CameraCalibration seen_by = truth;
  const auto gather = [&](std::int64_t frame, std::vector<Correspondence>* out) {
    for (int k = 0; k < 6; ++k) {
      const Eigen::Vector3d p(0.3 * std::sin(0.1 * static_cast<double>(frame) + k), 0.2 * k - 0.5, 0.2 + 0.3 * k);
      Eigen::Vector2d px;
      if (project(seen_by, p, &px)) out->push_back({p, px, 1.0});
    }
  };
  CameraTrackingOptions o;
  o.mcmc.iterations = 600;
  o.mcmc.chains = 2;
  CameraTracker t(o);
  CameraPoseEstimate start;
  start.camera = truth;
  start.mean_distance_px = 1.0;
  t.install(start, 0);
  MocapSequence mocap;
  t.maybe_schedule(100, 1, 0, 300, gather, truth.intrinsics, mocap);
  EXPECT_FALSE(t.prepare()) << "not due before camera_every_s";
  t.maybe_schedule(150, 1, 0, 300, gather, truth.intrinsics, mocap);
  std::optional<CameraJob> job = t.prepare();
  ASSERT_TRUE(job);
  EXPECT_FALSE(job->relocalise);
  EXPECT_TRUE(t.blocks(150 + o.delay_frames)) << "a step at its frame waits for the refresh";
  t.apply(CameraTracker::solve(*job), 1);
  EXPECT_FALSE(t.blocks(150 + o.delay_frames));
  t.take_effect_before(150 + o.delay_frames);
  EXPECT_FALSE(t.relocalising());
  // The tripod moves: the first high residual may be the warp's, the second relocalises.
  seen_by.cam_from_world.translation += Eigen::Vector3d(0.8, 0, 0);
  t.maybe_schedule(300, 1, 0, 450, gather, truth.intrinsics, mocap);
  EXPECT_FALSE(t.prepare());
  t.maybe_schedule(450, 1, 0, 600, gather, truth.intrinsics, mocap);
  job = t.prepare();
  ASSERT_TRUE(job);
  EXPECT_TRUE(job->relocalise);
  EXPECT_TRUE(t.relocalising());
  t.apply(CameraTracker::solve(*job), 2);
  EXPECT_TRUE(t.blocks(480)) << "an answer of another epoch is not held";
  t.drop_in_flight();
  EXPECT_FALSE(t.relocalising());
}

}  // namespace
}  // namespace mvalign
