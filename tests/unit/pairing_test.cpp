// Step 8 (recorded together: the warp is a line), the robust line under it, known timing on a
// short clip, time maps, and the credibility of a result.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include "align/pipeline/offline_aligner.hpp"
#include "align/temporal/robust_line.hpp"
#include "formats/time_map.hpp"
#include "unit/align_scene.hpp"

namespace mvalign {
namespace {

using test::Errors;
using test::Scene;
using test::evaluate;
using test::make_scene;

TEST(RobustLine, IgnoresAQuarterOfThePointsFarOff) {
  std::mt19937 rng(4);
  std::normal_distribution<double> noise(0, 0.5);
  std::uniform_real_distribution<double> wild(-300, 300);
  std::vector<double> x, y;
  for (int k = 0; k < 1000; ++k) {
    x.push_back(k * 0.1);
    y.push_back(20 + 100.003 * x.back() + (k % 4 == 1 ? wild(rng) : noise(rng)));  // 100 Hz mocap, 30 ppm drift
  }
  const RobustLine l = fit_robust_line(x, y, {});
  EXPECT_NEAR(l.b, 100.003, 0.001);
  EXPECT_NEAR(l.a, 20, 0.1);
  EXPECT_NEAR(l.sd, 0.5, 0.1);
  EXPECT_NEAR(l.inlier_share, 0.75, 0.02);
  RobustLineOptions plain;
  plain.robust_start = false;
  plain.passes = 0;
  const RobustLine ls = fit_robust_line(x, y, plain);
  EXPECT_GT(std::abs(ls.a - 20) + std::abs(ls.b - 100.003) * 100, 0.2) << "least squares alone is pulled off";
  EXPECT_EQ(fit_robust_line({}, {}, {}).count, 0);
  EXPECT_DOUBLE_EQ(fit_robust_line({1.0}, {3.0}, {}).at(1.0), 3.0);
}

// The mocap system started later than the camera: video frames before its first frame.
Scene mocap_starts_late(Scene s, int drop_frames) {
  MocapSequence m = s.mocap;
  m.resize(s.mocap.frame_count - drop_frames);
  for (int f = 0; f < m.frame_count; ++f)
    for (int j = 0; j < kJointCount; ++j) {
      m.joint_in_world_m[MocapSequence::at(f, joint_at(j))] = s.mocap.pos(f + drop_frames, joint_at(j));
      m.valid[MocapSequence::at(f, joint_at(j))] = s.mocap.has(f + drop_frames, joint_at(j));
    }
  s.mocap = std::move(m);
  for (double& t : s.true_mocap_time) t -= drop_frames / 100.0;
  return s;
}

TEST(Pairing, RecordedTogetherIsALineToAFractionOfAFrame) {
  const Scene s = mocap_starts_late(make_scene(0.0, 3), 650);  // the video starts 0.5 s before the mocap
  AlignInput in{&s.mocap, &s.detections, 30.0, s.camera.intrinsics, std::nullopt};
  Result<AlignmentRecord> rec = align_offline(in);
  ASSERT_TRUE(rec) << rec.status().message();
  const Errors e = evaluate(s, *rec);
  double worst_ms = 0;
  for (std::size_t r = 0; r < rec->frames.size(); ++r) worst_ms = std::max(worst_ms, 1e3 * std::abs(rec->frames[r].mocap_time_s - s.true_mocap_time[r]));
  std::printf("  together: %s; temporal median %.2f ms, max %.2f ms, rate %.6f; spatial mean %.2f px\n", rec->pairing.reason.c_str(),
              e.temporal_median_ms, worst_ms, rec->pairing.line.scale, e.spatial_mean_px);
  EXPECT_TRUE(rec->pairing.together) << rec->pairing.reason;
  EXPECT_EQ(rec->pairing.asked, "auto");
  // This scene's slow procedural motion under 4 px noise tells time to a few ms only: with the
  // true camera and the true joints' detections, the fit is best 8 ms from the truth.
  EXPECT_LT(e.temporal_median_ms, 12.0) << "a third of a frame";
  EXPECT_LT(worst_ms, 33.3) << "within a video frame everywhere, the frames before the mocap included";
  EXPECT_NEAR(rec->pairing.line.scale, 1.0, 100e-6) << "no drift on driftless clocks";
  EXPECT_EQ(rec->pairing.rows_before_mocap, 15);
  EXPECT_LT(rec->frames[0].mocap_time_s, 0) << "a frame before the mocap keeps its time on the line";
  EXPECT_TRUE(std::isnan(rec->frames[0].projected_px[0].x())) << "... and has no mocap to show";
  EXPECT_TRUE(rec->credibility.credible);
}

TEST(Pairing, AnotherTakeIsApartAndTogetherAskedForIsQuestioned) {
  const Scene s = make_scene(0.8, 5);  // the video performer runs up to 0.8 s ahead and behind
  AlignInput in{&s.mocap, &s.detections, 30.0, s.camera.intrinsics, std::nullopt};
  Result<AlignmentRecord> rec = align_offline(in);
  ASSERT_TRUE(rec) << rec.status().message();
  EXPECT_FALSE(rec->pairing.together) << rec->pairing.reason;
  EXPECT_LT(evaluate(s, *rec).temporal_median_ms, 50.0);
  OfflineAlignOptions together;
  together.pairing = "together";
  Result<AlignmentRecord> forced = align_offline(in, together);
  ASSERT_TRUE(forced) << forced.status().message();
  EXPECT_TRUE(forced->pairing.together);
  const auto said = std::find_if(forced->warnings.begin(), forced->warnings.end(), [](const std::string& w) { return w.find("disagree") != std::string::npos; });
  ASSERT_NE(said, forced->warnings.end()) << "the data contradict the pairing asked for";
  EXPECT_NE(said->find("video frames off the line: "), std::string::npos) << *said;
  together.pairing = "both";
  EXPECT_FALSE(align_offline(in, together)) << "an unknown pairing is refused";
}

// A sync box (or one trigger) gives the timing: a clip of 1.5 s is enough for the camera.
TEST(Pairing, KnownTimingAlignsAClipOfASecondAndAHalf) {
  Scene s = make_scene(0.0, 3, 1.5);
  AlignInput in{&s.mocap, &s.detections, 30.0, s.camera.intrinsics, std::nullopt, &s.true_mocap_time};
  Result<AlignmentRecord> rec = align_offline(in);
  ASSERT_TRUE(rec) << rec.status().message();
  EXPECT_EQ(rec->pairing.asked, "known");
  EXPECT_LT(rotation_error_deg(rec->camera.camera.cam_from_world.rotation, s.camera.cam_from_world.rotation), 2.0);
  EXPECT_LT(evaluate(s, *rec).spatial_mean_px, 8.5);
  // Frames the timing puts past the mocap: said, and the rest aligned.
  std::vector<double> late = s.true_mocap_time;
  for (std::size_t r = 30; r < late.size(); ++r) late[r] += 100;
  in.known_mocap_time_s = &late;
  Result<AlignmentRecord> partly = align_offline(in);
  ASSERT_TRUE(partly) << partly.status().message();
  ASSERT_FALSE(partly->warnings.empty());
  EXPECT_NE(partly->warnings.back().find("15 video frames outside the mocap"), std::string::npos) << partly->warnings.back();
  for (double& t : late) t += 100;
  EXPECT_FALSE(align_offline(in)) << "every frame outside the mocap: nothing to align";
}

// Nothing to align: a mocap and a video of two different routines. The method still returns its
// best fit; the result says it is not to be believed, and which parts fail.
TEST(Credibility, DifferentRoutinesAreNotCredible) {
  const Scene mocap_scene = make_scene(0.0, 3), video_scene = make_scene(0.0, 11);
  AlignInput in{&mocap_scene.mocap, &video_scene.detections, 30.0, video_scene.camera.intrinsics, std::nullopt};
  Result<AlignmentRecord> rec = align_offline(in);
  ASSERT_TRUE(rec) << rec.status().message();
  for (const CredibilityPart& p : rec->credibility.parts) std::printf("  %s %s: %s\n", p.ok ? "ok " : "NOT", p.name.c_str(), p.detail.c_str());
  EXPECT_FALSE(rec->credibility.credible);
  const auto time = std::find_if(rec->credibility.parts.begin(), rec->credibility.parts.end(), [](const CredibilityPart& p) { return p.name == "time"; });
  ASSERT_NE(time, rec->credibility.parts.end());
  EXPECT_FALSE(time->ok) << "any moment of the other routine fits as badly: " << time->detail;
  in.mocap = &video_scene.mocap;
  Result<AlignmentRecord> same = align_offline(in);
  ASSERT_TRUE(same) << same.status().message();
  EXPECT_TRUE(same->credibility.credible);
  EXPECT_LT(same->credibility.time_contrast, 0.6);
}

TEST(TimeMap, ReadsAlignmentTablesAndRefusesMapsThatGoBack) {
  Result<TimeMap> m = parse_time_map("# from a sync box\nvideo_frame,mocap_time_s,r_shoulder_x\n0,1.0,5\n10,1.5,5\n20,nan,5\n30,2.5,5\n", "map.csv");
  ASSERT_TRUE(m) << m.status().message();
  EXPECT_EQ(m->video_frame, (std::vector<std::int64_t>{0, 10, 30})) << "a frame without a time is left out";
  KeypointSequence kp;
  kp.frame_index = {0, 5, 10, 20};
  kp.keypoints.resize(4 * kJointCount);
  Result<std::vector<double>> t = times_from_map(*m, kp, "map.csv");
  ASSERT_TRUE(t) << t.status().message();
  EXPECT_DOUBLE_EQ((*t)[1], 1.25);
  EXPECT_DOUBLE_EQ((*t)[3], 2.0) << "linear between the map's frames";
  kp.frame_index.push_back(31);
  Result<std::vector<double>> beyond = times_from_map(*m, kp, "map.csv");
  ASSERT_FALSE(beyond);
  EXPECT_NE(beyond.status().message().find("map.csv covers video frames 0-30, not 1 of the keypoints' frames (31-31)"), std::string::npos)
      << beyond.status().message();
  Result<TimeMap> back = parse_time_map("video_frame,mocap_time_s\n0,1.0\n1,0.9\n", "back.csv");
  ASSERT_FALSE(back);
  EXPECT_NE(back.status().message().find("back.csv:3: mocap time 0.900000 s at video frame 1 is before 1.000000 s at frame 0"), std::string::npos)
      << back.status().message();
  EXPECT_FALSE(parse_time_map("video_frame,mocap_time_s\n3,1.0\n2,2.0\n", "x.csv")) << "frames must increase";
  Result<TimeMap> header = parse_time_map("frame,time\n0,1\n", "h.csv");
  ASSERT_FALSE(header);
  EXPECT_NE(header.status().message().find("h.csv:1: the header must name video_frame and mocap_time_s"), std::string::npos);
  EXPECT_FALSE(parse_time_map("video_frame,mocap_time_s\n0,abc\n", "n.csv"));
  EXPECT_FALSE(parse_time_map("video_frame,mocap_time_s\n1.5,1\n", "n.csv")) << "whole frame numbers";
  const std::vector<double> sync = times_from_sync(kp, 50.0, -2.0);
  EXPECT_DOUBLE_EQ(sync[2], -2.0 + 10 / 50.0);
}

}  // namespace
}  // namespace mvalign
