#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "align/online/keypoint_rows.hpp"
#include "align/pipeline/offline_aligner.hpp"
#include "sim/camera/observe.hpp"
#include "sim/performer/procedural_performer.hpp"
#include "sim/session/session.hpp"
#include "unit/align_scene.hpp"

namespace mvalign {
namespace {

using test::Errors;
using test::Scene;
using test::evaluate;
using test::make_scene;
using test::scene_camera;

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
  EXPECT_NEAR(rec->global.offset_s, 6.0, 0.25) << "the global step only starts the warp";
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

// Paper Fig. 6: the mocap performer does one movement twice (4 s of it repeated), the video
// performer once. The warp must follow with a cliff: mocap time races ahead by the repeat.
TEST(OfflineAligner, FollowsARepeatedMovementWithACliff) {
  sim::PerformerOptions po;
  po.duration_s = 70;
  po.seed = 9;
  const MocapSequence perf = *sim::synthesize_performance(po);
  const int a = 3000, b = 3400;  // [30 s, 34 s) at 100 Hz, performed twice in the mocap
  MocapSequence mocap = perf;
  mocap.resize(perf.frame_count + (b - a));
  for (int f = 0; f < mocap.frame_count; ++f)
    for (int j = 0; j < kJointCount; ++j) {
      mocap.joint_in_world_m[MocapSequence::at(f, joint_at(j))] = perf.pos(f < b ? f : f - (b - a), joint_at(j));
      mocap.valid[MocapSequence::at(f, joint_at(j))] = 1;
    }
  std::vector<double> t;
  for (int v = 0; v < 60 * 30; ++v) t.push_back(v / 30.0 + 2.0);
  const sim::Observation seen = sim::observe(perf, scene_camera(), t, 30.0, sim::DetectorModel::simple(), 3);
  AlignInput in{&mocap, &seen.detected, 30.0, scene_camera().intrinsics, std::nullopt};
  Result<AlignmentRecord> rec = align_offline(in);
  ASSERT_TRUE(rec) << rec.status().message();
  // Before the repeat the video matches mocap time t, after it t + 4 s; inside it, either copy.
  int off = 0;
  double steepest = 0;
  for (std::size_t r = 0; r < rec->frames.size(); ++r) {
    const double m = rec->frames[r].mocap_time_s, tv = t[r];
    const double e = tv < 30 ? std::abs(m - tv) : tv >= 34 ? std::abs(m - tv - 4) : std::min(std::abs(m - tv), std::abs(m - tv - 4));
    off += e > 0.2;
    if (r >= 30) steepest = std::max(steepest, m - rec->frames[r - 30].mocap_time_s);  // mocap seconds per video second
  }
  std::printf("  repeated movement: %d of %zu frames off by more than 0.2 s; steepest: %.1f s of mocap in 1 s of video\n", off,
              rec->frames.size(), steepest);
  EXPECT_LT(off, static_cast<int>(rec->frames.size()) / 50);
  EXPECT_GT(steepest, 3.0) << "the warp has a cliff";
}

// Another take, the mocap performer doing a form (cloud hands) once more: the head-height start
// is right before the repeat and 2.4-8 s behind after it. A CCA fitted along that start learns
// directions that hold the warp there (36.4 px, 8.7 s off at the end); the more regularised CCA
// of each round fits clearly better and is kept.
TEST(OfflineAligner, AFormDoneOnceMoreInTheMocapOfAnotherTake) {
  sim::SessionOptions so;
  so.pairing = sim::Pairing::kIntraSubject;
  so.mistake = sim::Mistake::kRepeat;
  so.mocap.duration_s = 90;
  const sim::Session s = *sim::synthesize_session(so);
  AlignInput in{&s.mocap.mocap, &s.seen.detected, so.clock.rate_hz, s.rig.nominal.intrinsics, std::nullopt};
  const auto errors = [&](const OfflineAlignOptions& o) {
    Result<AlignmentRecord> rec = align_offline(in, o);
    EXPECT_TRUE(rec) << rec.status().message();
    std::vector<double> dt;
    for (std::size_t r = 0; rec && r < rec->frames.size(); ++r)
      dt.push_back(std::abs(rec->frames[r].mocap_time_s - s.true_mocap_time_s[r]));
    std::sort(dt.begin(), dt.end());
    return dt.empty() ? std::make_pair(1e9, 1e9) : std::make_pair(dt[dt.size() / 2], dt[dt.size() * 9 / 10]);
  };
  OfflineAlignOptions single;
  single.ctw_alternative_regularisation = 0;
  const auto [median_s, p90_s] = errors({});
  const auto [single_median_s, single_p90_s] = errors(single);
  std::printf("  a form once more in the mocap: temporal median %.1f ms, p90 %.1f ms (one CCA regularisation: %.1f / %.1f ms)\n",
              1e3 * median_s, 1e3 * p90_s, 1e3 * single_median_s, 1e3 * single_p90_s);
  EXPECT_LT(median_s, 0.04);
  EXPECT_LT(p90_s, 0.2) << "after the repeat too";
  EXPECT_GT(single_p90_s, 1.0) << "the failure this guards against is still there to guard against";
}

// Live, the first alignment runs on the first 20 s of video with the mocap that has arrived by
// then (the video starts 3 s into it): the head-height map sends the last frames past the
// mocap's end, and a camera-free coarse warp screened better while it settled 1-3 s early over
// frames 120-360 (median 0.45 s, p90 2.9 s). Every close start now runs every round; the best final fit wins.
TEST(OfflineAligner, AlignsTheFirstSecondsOfALiveSession) {
  sim::SessionOptions so;  // the built-in session's (mvalign sample)
  so.mocap.duration_s = 300;
  const sim::Session s = *sim::synthesize_session(so);
  const int video_rows = 600;
  MocapSequence mocap = s.mocap.mocap;
  const int mocap_frames = static_cast<int>(23.0 * mocap.rate_hz);
  mocap.frame_count = mocap_frames;
  mocap.joint_in_world_m.resize(static_cast<std::size_t>(mocap_frames) * kJointCount);
  mocap.valid.resize(static_cast<std::size_t>(mocap_frames) * kJointCount);
  const KeypointSequence video = rows_of(s.seen.detected, 0, video_rows);
  AlignInput in{&mocap, &video, so.clock.rate_hz, s.rig.nominal.intrinsics, std::nullopt};
  Result<AlignmentRecord> rec = align_offline(in);
  ASSERT_TRUE(rec) << rec.status().message();
  std::vector<double> dt;
  for (int r = 0; r < video_rows; ++r) dt.push_back(std::abs(rec->frames[static_cast<std::size_t>(r)].mocap_time_s - s.true_mocap_time_s[static_cast<std::size_t>(r)]));
  std::sort(dt.begin(), dt.end());
  std::printf("  first 20 s: temporal median %.1f ms, p90 %.1f ms, start: %s\n", 1e3 * dt[dt.size() / 2], 1e3 * dt[dt.size() * 9 / 10], rec->start.c_str());
  EXPECT_LT(dt[dt.size() / 2], 0.05);
  EXPECT_LT(dt[dt.size() * 9 / 10], 0.3) << "no stretch of seconds placed early (it was 2.9 s)";
}

// The routine done twice, recorded together, the first 20 s of video against the whole mocap:
// both repetitions fit, the one filmed better (the global map's rate, fitted on 20 s, read 0.97
// and lost the screen to the other repetition at rate 1), with the options the live aligner's
// first alignment sets. Every start is reported.
TEST(OfflineAligner, PlacesAStretchOfARepeatedRoutineInItsOwnRepetition) {
  sim::SessionOptions so;
  so.mocap.duration_s = 60;
  so.mocap.repetitions = 2;
  const sim::Session s = *sim::synthesize_session(so);
  const KeypointSequence video = rows_of(s.seen.detected, 0, 600);
  AlignInput in{&s.mocap.mocap, &video, so.clock.rate_hz, s.rig.nominal.intrinsics, std::nullopt};
  OfflineAlignOptions o;  // as the live aligner's first alignment runs it
  o.rival_screen_ratio = 1.6;
  o.best_peak_at_rate_1 = true;
  Result<AlignmentRecord> rec = align_offline(in, o);
  ASSERT_TRUE(rec) << rec.status().message();
  std::vector<double> dt;
  for (int r = 0; r < 600; ++r) dt.push_back(std::abs(rec->frames[static_cast<std::size_t>(r)].mocap_time_s - s.true_mocap_time_s[static_cast<std::size_t>(r)]));
  std::sort(dt.begin(), dt.end());
  EXPECT_LT(dt[dt.size() / 2], 0.02) << "in the first repetition, not 80 s later";
  ASSERT_GE(rec->hypotheses.size(), 2u);
  EXPECT_EQ(rec->hypotheses[0].name, rec->start);
  EXPECT_TRUE(std::isfinite(rec->hypotheses[0].final_px));
  EXPECT_NEAR(rec->hypotheses[0].first_mocap_s, s.true_mocap_time_s[0], 0.1);
  bool other_repetition = false;
  for (const StartHypothesis& h : rec->hypotheses)
    other_repetition |= std::isfinite(h.final_px) && h.first_mocap_s > s.true_mocap_time_s[0] + 30 && h.final_px > rec->hypotheses[0].final_px;
  EXPECT_TRUE(other_repetition) << "the other repetition was weighed, and fitted worse";
}

// Sync-box timestamps give the warp (here the true one, a slow nonlinear warp): the method only
// fits the camera, and the warp comes out as it went in.
TEST(OfflineAligner, AKnownWarpIsKept) {
  const Scene s = make_scene(0.8, 5);
  AlignInput in{&s.mocap, &s.detections, 30.0, s.camera.intrinsics, std::nullopt, &s.true_mocap_time};
  Result<AlignmentRecord> rec = align_offline(in);
  ASSERT_TRUE(rec) << rec.status().message();
  EXPECT_EQ(rec->start, "sync-box timestamps");
  EXPECT_DOUBLE_EQ(rec->global.confidence, 1.0);
  EXPECT_NEAR(rec->global.offset_s, 6.0, 0.5) << "the line through a warp that swings 0.8 s";
  const Errors e = evaluate(s, *rec);
  EXPECT_LT(e.temporal_p95_ms, 0.01);
  EXPECT_LT(e.spatial_mean_px, 8.5);
  EXPECT_LT(rotation_error_deg(rec->camera.camera.cam_from_world.rotation, s.camera.cam_from_world.rotation), 1.0);
  std::vector<double> short_warp(s.true_mocap_time.begin(), s.true_mocap_time.begin() + 10);
  in.known_mocap_time_s = &short_warp;
  EXPECT_FALSE(align_offline(in)) << "one mocap time per keypoint row";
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
  // Only head and neck detected: a message naming the joints that are missing.
  KeypointSequence few = s.detections;
  for (int f = 0; f < few.frame_count(); ++f)
    for (int j = 0; j < kJointCount; ++j)
      if (joint_at(j) != Joint::kHead && joint_at(j) != Joint::kNeck) few.keypoints[KeypointSequence::at(f, joint_at(j))].confidence = 0;
  in = {&s.mocap, &few, 30.0, s.camera.intrinsics, std::nullopt};
  Result<AlignmentRecord> sparse = align_offline(in);
  ASSERT_FALSE(sparse);
  EXPECT_NE(sparse.status().message().find("too few joints in the keypoints: l_shoulder, r_shoulder, l_hip, r_hip detected"), std::string::npos)
      << sparse.status().message();
}

}  // namespace
}  // namespace mvalign
