// Each stage of the offline method on its own (offline_stages.hpp), on a synthetic scene with a
// known camera and warp.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "align/pipeline/offline_stages.hpp"
#include "sim/session/session.hpp"
#include "unit/align_scene.hpp"

namespace mvalign {
namespace {

using test::Scene;

// 40 s of the simulator's Taiji routine (simultaneous pairing, the video 3 s into the mocap,
// CPM-like detections) and its context.
struct Staged {
  Scene scene;
  OfflineAlignOptions options;
  AlignContext context;
  Warp truth;  // the true warp [mocap frames]
};

const Staged& staged() {
  static const Staged* s = [] {
    auto* out = new Staged;
    sim::SessionOptions so;
    so.mocap.duration_s = 45;
    sim::Session session = *sim::synthesize_session(so);
    out->scene.mocap = std::move(session.mocap.mocap);
    out->scene.detections = std::move(session.seen.detected);
    out->scene.truth = std::move(session.seen.truth);
    out->scene.true_mocap_time = session.true_mocap_time_s;
    out->scene.camera = session.rig.nominal;
    const AlignInput in{&out->scene.mocap, &out->scene.detections, so.clock.rate_hz, out->scene.camera.intrinsics, std::nullopt};
    out->context = *make_align_context(in, out->options);
    for (double t : out->scene.true_mocap_time) out->truth.push_back((t - out->scene.mocap.start_time_s) * out->scene.mocap.rate_hz);
    return out;
  }();
  return *s;
}

Warp shifted(const Warp& w, double frames) {
  Warp out = w;
  for (double& f : out) f += frames;
  return out;
}

// Median |a - b| [mocap frames].
double median_gap(const Warp& a, const Warp& b) {
  std::vector<double> d;
  for (std::size_t i = 0; i < a.size(); ++i) d.push_back(std::abs(a[i] - b[i]));
  return median_of(d);
}

TEST(OfflineStages, RefusesInputItCannotWorkOn) {
  const Scene& s = staged().scene;
  AlignInput in{&s.mocap, &s.detections, 30.0, s.camera.intrinsics, std::nullopt};
  EXPECT_TRUE(check_align_input(in));
  in.intrinsics.width_px = 0;
  EXPECT_NE(check_align_input(in).message().find("image size"), std::string::npos);
  in.intrinsics = s.camera.intrinsics;
  const std::vector<double> short_warp(5, 1.0);
  in.known_mocap_time_s = &short_warp;
  EXPECT_NE(check_align_input(in).message().find("one mocap time per keypoint row"), std::string::npos);
  in.known_mocap_time_s = nullptr;
  in.keypoints = nullptr;
  EXPECT_FALSE(check_align_input(in));
}

TEST(OfflineStages, TheContextGuessesALensWhenTheFocalIsUnknown) {
  const Scene& s = staged().scene;
  OfflineAlignOptions o;
  Intrinsics size_only;
  size_only.width_px = 1280;
  size_only.height_px = 720;
  const AlignInput in{&s.mocap, &s.detections, 30.0, size_only, std::nullopt};
  const AlignContext c = *make_align_context(in, o);
  EXPECT_TRUE(c.focal_guessed);
  EXPECT_TRUE(c.camera.estimate_focal);
  EXPECT_NEAR(c.intrinsics.fx_px, 0.96 * 1280, 1e-9);
  EXPECT_DOUBLE_EQ(c.intrinsics.cx_px, 640);
  EXPECT_EQ(c.rows(), s.detections.frame_count());
  EXPECT_GT(c.head_height_m, 1.3);
  EXPECT_LT(c.head_height_m, 2.0);
  EXPECT_FALSE(staged().context.focal_guessed);
}

TEST(OfflineStages, LinearWarpAndItsTimeMap) {
  const AlignContext& c = staged().context;
  const Warp w = linear_warp(c, 1.0, 3.0);
  EXPECT_LT(median_gap(w, staged().truth), 1.0) << "the session's video runs 3 s into the mocap";
  std::vector<double> mocap_time_s;
  for (int r = 0; r < c.rows(); ++r) mocap_time_s.push_back(1.0002 * c.video_time_s(r) + 2.5);
  const LinearTimeMap map = fit_time_map(c, mocap_time_s);
  const Warp known = known_warp(c, mocap_time_s);
  EXPECT_NEAR(known[10], (mocap_time_s[10] - c.mocap.start_time_s) * c.mocap.rate_hz, 1e-9);
  EXPECT_NEAR(map.scale, 1.0002, 1e-9);
  EXPECT_NEAR(map.offset_s, 2.5, 1e-9);
  EXPECT_NEAR(map.drift_ppm, 200, 1e-3);
}

TEST(OfflineStages, FramesOutsideTheMocapCountAtTheClamp) {
  const AlignContext& c = staged().context;
  Warp w = staged().truth;
  EXPECT_EQ(frames_outside(c, w), 0);
  EXPECT_DOUBLE_EQ(start_score(c, w, 4.0), 4.0);
  for (std::size_t r = 0; r < w.size() / 4; ++r) w[r] = -1;
  EXPECT_EQ(frames_outside(c, w), static_cast<int>(w.size() / 4));
  const double inside = 1.0 - static_cast<double>(w.size() / 4) / static_cast<double>(w.size());
  EXPECT_NEAR(start_score(c, w, 4.0), inside * 4.0 + (1 - inside) * c.camera.clamp_px, 1e-9);
}

TEST(OfflineStages, CorrespondencesSpreadOverTheVideoAndMoveByTheOffsets) {
  const AlignContext& c = staged().context;
  const std::vector<Correspondence> corr = camera_correspondences(c, staged().truth);
  // camera_frames rows, most of the joints each.
  EXPECT_GT(corr.size(), static_cast<std::size_t>(c.options->camera_frames * kJointCount / 2));
  EXPECT_LE(corr.size(), static_cast<std::size_t>((c.options->camera_frames + 1) * kJointCount));
  // Under the true camera the detections sit near the projections (the CPM-like detector's
  // spread and bias), 10 video frames later they do not.
  EXPECT_LT(mean_clamped_distance(staged().scene.camera, corr, 100), 16.0);
  EXPECT_LT(mean_clamped_distance(staged().scene.camera, corr, 100),
            0.8 * mean_clamped_distance(staged().scene.camera, camera_correspondences(c, shifted(staged().truth, 33)), 100));
  std::vector<FrameCorrection> offsets(static_cast<std::size_t>(c.rows()));
  for (FrameCorrection& f : offsets) f.offset_px = {30, -20};
  const std::vector<Correspondence> moved = camera_correspondences(c, staged().truth, &offsets);
  ASSERT_EQ(moved.size(), corr.size());
  EXPECT_DOUBLE_EQ(moved[3].pixel.x(), corr[3].pixel.x() - 30);
  EXPECT_DOUBLE_EQ(moved[3].pixel.y(), corr[3].pixel.y() + 20);
}

TEST(OfflineStages, TheCoarseWarpFindsTheVideoInTheMocap) {
  const std::optional<Warp> w = coarse_warp(staged().context);
  ASSERT_TRUE(w);
  EXPECT_LT(median_gap(*w, staged().truth), 50) << "within 0.5 s without a camera";
}

TEST(OfflineStages, CandidatesAndTheirScreen) {
  const AlignContext& c = staged().context;
  LinearTimeMap global;
  global.offset_s = 8.0;  // 5 s wrong, and unsure, with the true offset as the next-best peak
  global.confidence = 0.1;
  global.alternatives = {{3.0, 0.9}};
  std::vector<StartCandidate> candidates = start_candidates(c, global, linear_warp(c, 1.0, 8.0));
  ASSERT_EQ(candidates.size(), 3u);
  EXPECT_EQ(candidates[0].name.rfind("head-height offset 8", 0), 0u);
  EXPECT_EQ(candidates[1].name.rfind("head-height offset 3", 0), 0u);
  EXPECT_EQ(candidates[2].name, "coarse CTW");
  const std::vector<std::size_t> finalists = screen_starts(c, &candidates);
  ASSERT_FALSE(finalists.empty());
  EXPECT_NE(finalists[0], 0u) << "the wrong offset screens worst";
  EXPECT_LT(candidates[1].screen, candidates[0].screen);
  EXPECT_LE(finalists.size(), static_cast<std::size_t>(c.options->max_finalists));
  // A fitted rate off 1 (20 s of a routine that repeats, a short stretch) could lose the best
  // peak the screen against its alternatives at rate 1: it competes at rate 1 too.
  global.scale = 0.97;
  OfflineAlignOptions at_rate_1 = *c.options;
  at_rate_1.best_peak_at_rate_1 = true;
  AlignContext live = c;
  live.options = &at_rate_1;
  EXPECT_EQ(start_candidates(c, global, linear_warp(c, 0.97, 8.0)).size(), 3u) << "off by default";
  std::vector<StartCandidate> rated = start_candidates(live, global, linear_warp(c, 0.97, 8.0));
  ASSERT_EQ(rated.size(), 4u);
  EXPECT_EQ(rated[1].name, rated[0].name + " at rate 1");
  EXPECT_NEAR(rated[1].warp.back() - rated[1].warp.front(), (rated[1].warp.size() - 1) * c.mocap.rate_hz / c.video_rate_hz, 1e-6);
  EXPECT_EQ(rated[2].name.rfind("head-height offset 3", 0), 0u);
  global.scale = 1.0;
  // A confident map has no alternatives; one candidate is not screened.
  global.confidence = 0.9;
  OfflineAlignOptions no_coarse;
  no_coarse.coarse_rate_hz = 0;
  AlignContext plain = c;
  plain.options = &no_coarse;
  std::vector<StartCandidate> one = start_candidates(plain, global, linear_warp(c, 1.0, 3.0));
  ASSERT_EQ(one.size(), 1u);
  EXPECT_EQ(screen_starts(plain, &one), std::vector<std::size_t>{0});
  EXPECT_DOUBLE_EQ(one[0].screen, 0.0);
}

TEST(OfflineStages, AWarpRoundPullsAShiftedWarpBack) {
  const AlignContext& c = staged().context;
  const Warp start = shifted(staged().truth, 40);  // 0.4 s late
  Result<WarpRound> round = warp_round(c, staged().scene.camera, start);
  ASSERT_TRUE(round) << round.status().message();
  EXPECT_LT(median_gap(round->warp, staged().truth), 5) << "back within half a video frame";
  EXPECT_GT(round->change_frames, 8) << "about 12 video frames of change";
  EXPECT_GE(round->ctw_iterations, 1);
}

TEST(OfflineStages, RoundsConvergeOnCameraAndWarp) {
  const AlignContext& c = staged().context;
  Result<Rounds> r = run_rounds(c, shifted(staged().truth, 30), std::nullopt);
  ASSERT_TRUE(r) << r.status().message();
  EXPECT_TRUE(r->converged);
  EXPECT_GE(r->history.size(), 2u);
  EXPECT_LT(median_gap(r->warp, staged().truth), 3.4) << "within a video frame";
  EXPECT_LT(rotation_error_deg(r->camera.camera.cam_from_world.rotation, staged().scene.camera.cam_from_world.rotation), 1.0);
  EXPECT_DOUBLE_EQ(r->score, start_score(c, r->warp, r->camera.mean_distance_px));
}

TEST(OfflineStages, FrameOffsetsTakeUpAShiftOfTheBody) {
  const AlignContext& c = staged().context;
  // The detections of the true scene moved 25 px right: the offsets take it up.
  Staged moved = staged();
  for (Keypoint2& k : moved.context.cleaned.keypoints.keypoints) k.x_px += 25;
  const FramePairing pairing = pair_frames(moved.context, moved.scene.camera, moved.truth);
  const FramePairing plain = pair_frames(c, staged().scene.camera, staged().truth);
  std::vector<double> dx;
  for (std::size_t r = 0; r < pairing.corrections.size(); ++r) dx.push_back(pairing.corrections[r].offset_px.x() - plain.corrections[r].offset_px.x());
  EXPECT_NEAR(median_of(dx), 25, 0.5);
  EXPECT_NEAR(corrected_distance(pairing, 100), corrected_distance(plain, 100), 0.5);
  EXPECT_LT(corrected_distance(plain, 100), 16.0);
  // From a camera 2 degrees off, the refit under offsets fits at least as well.
  CameraPoseEstimate off;
  off.camera = staged().scene.camera;
  off.camera.cam_from_world.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(2 * M_PI / 180, Eigen::Vector3d::UnitY())) * off.camera.cam_from_world.rotation;
  const CameraPoseEstimate refit = refit_under_offsets(c, staged().truth, off);
  EXPECT_LE(corrected_distance(pair_frames(c, refit.camera, staged().truth), 100),
            corrected_distance(pair_frames(c, off.camera, staged().truth), 100));
}

TEST(OfflineStages, SubframeRefinementFindsAHalfFrameShift) {
  const AlignContext& c = staged().context;
  const double per_video = c.mocap.rate_hz / c.video_rate_hz;
  const Warp refined = refine_subframe(c, staged().scene.camera, shifted(staged().truth, 0.6 * per_video));
  EXPECT_LT(median_gap(refined, staged().truth), 0.25 * per_video) << "from 0.6 to within a quarter of a video frame";
}

TEST(OfflineStages, AssembledFramesCarryTheOffsetAndTheResiduals) {
  const AlignContext& c = staged().context;
  const FramePairing pairing = pair_frames(c, staged().scene.camera, staged().truth);
  const std::vector<FrameAlignment> frames = assemble_frames(c, staged().truth, pairing);
  ASSERT_EQ(frames.size(), static_cast<std::size_t>(c.rows()));
  const std::size_t r = 100;
  EXPECT_EQ(frames[r].video_frame, c.keypoints().frame_index[r]);
  EXPECT_NEAR(frames[r].mocap_time_s, staged().scene.true_mocap_time[r], 1e-9);
  EXPECT_EQ(frames[r].offset_px, pairing.corrections[r].offset_px);
  for (std::size_t f = 0; f < frames.size(); ++f)
    for (int j = 0; j < kJointCount; ++j) {
      const Keypoint2& d = c.keypoints().keypoints[KeypointSequence::at(static_cast<int>(f), joint_at(j))];
      const float residual = frames[f].residual_px[static_cast<std::size_t>(j)];
      if (d.confidence > 0) {
        EXPECT_NEAR(residual, (Eigen::Vector2d(d.x_px, d.y_px) - frames[f].projected_px[static_cast<std::size_t>(j)]).norm(), 1e-3);
      } else {
        EXPECT_EQ(residual, -1.0f) << "no detection: no residual";
      }
    }
}

}  // namespace
}  // namespace mvalign
