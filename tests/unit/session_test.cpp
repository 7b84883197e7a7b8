#include <gtest/gtest.h>

#include <cmath>

#include "io/recording/session_recording.hpp"
#include "io/wire/envelope_codec.hpp"
#include "sim/session/session.hpp"
#include "sim/session/session_files.hpp"

namespace mvalign {
namespace {

using sim::Pairing;

sim::SessionOptions short_session(Pairing pairing) {
  sim::SessionOptions o;
  o.pairing = pairing;
  o.mocap.duration_s = 60;
  return o;
}

TEST(Session, TrueJointsReprojectToThemselves) {
  sim::SessionOptions o = short_session(Pairing::kIntraSubject);
  o.camera.pan_deg = 5;
  o.camera.zoom = 0.1;
  const sim::Session s = *sim::synthesize_session(o);
  ASSERT_GT(s.frames.size(), 1000u);
  for (std::size_t i = 0; i < s.frames.size(); i += 13) {
    std::array<Eigen::Vector3d, kJointCount> joints;
    ASSERT_TRUE(sim::joints_at(s.video.mocap, s.frames[i].true_time_s, &joints));
    for (int j = 0; j < kJointCount; ++j) {
      const Keypoint2& t = s.seen.truth.keypoints[KeypointSequence::at(static_cast<int>(i), joint_at(j))];
      Eigen::Vector2d px;
      ASSERT_TRUE(project(s.camera_per_frame[i], joints[static_cast<std::size_t>(j)], &px));
      ASSERT_GT(t.confidence, 0) << "the rig frames the whole performance";
      EXPECT_NEAR(t.x_px, px.x(), 1e-3);
      EXPECT_NEAR(t.y_px, px.y(), 1e-3);
    }
  }
  // Pan and zoom: the camera moves, its centre stays.
  EXPECT_GT(std::abs(s.camera_per_frame[300].intrinsics.fx_px - s.camera_per_frame[0].intrinsics.fx_px), 1.0);
  EXPECT_LT((s.camera_per_frame[300].centre_in_world() - s.camera_per_frame[0].centre_in_world()).norm(), 1e-9);
}

TEST(Session, ABumpedTripodStandsFurtherRoundThePerformer) {
  sim::SessionOptions o = short_session(Pairing::kSimultaneous);
  o.camera.bump_at_s = 30;
  o.camera.bump_deg = 20;
  const sim::Session s = *sim::synthesize_session(o);
  const CameraCalibration before = s.rig.at(29.9), after = s.rig.at(30.0);
  EXPECT_LT((before.centre_in_world() - s.rig.nominal.centre_in_world()).norm(), 1e-9) << "still before";
  // The centre turned 20 degrees about the vertical through the performance, at the same
  // distance and height, and the performance's centre stays where it was in the image.
  const Eigen::Vector3d c0 = before.centre_in_world() - s.rig.looks_at_m, c1 = after.centre_in_world() - s.rig.looks_at_m;
  EXPECT_NEAR(c1.norm(), c0.norm(), 1e-9);
  EXPECT_NEAR(c1.z(), c0.z(), 1e-9);
  EXPECT_NEAR(std::atan2(c1.y(), c1.x()) - std::atan2(c0.y(), c0.x()), 20 * M_PI / 180, 1e-9);
  Eigen::Vector2d p0, p1;
  ASSERT_TRUE(project(before, s.rig.looks_at_m, &p0) && project(after, s.rig.looks_at_m, &p1));
  EXPECT_LT((p1 - p0).norm(), 1e-6);
  // Each frame is seen from one of the two, the first frames from the first.
  int moved = 0;
  for (std::size_t i = 0; i < s.frames.size(); ++i) {
    const bool is_after = (s.camera_per_frame[i].centre_in_world() - after.centre_in_world()).norm() < 1e-9;
    ASSERT_TRUE(is_after || (s.camera_per_frame[i].centre_in_world() - before.centre_in_world()).norm() < 1e-9) << "frame " << i;
    moved += is_after;
  }
  EXPECT_FALSE((s.camera_per_frame[0].centre_in_world() - after.centre_in_world()).norm() < 1e-9);
  EXPECT_GT(moved, 600);
}

TEST(Session, TheWarpIsMonotonicAndTheIdentityWhenSimultaneous) {
  for (Pairing p : {Pairing::kSimultaneous, Pairing::kIntraSubject, Pairing::kInterSubject}) {
    for (sim::Mistake m : {sim::Mistake::kNone, sim::Mistake::kRepeat, sim::Mistake::kSkip}) {
      if (p == Pairing::kSimultaneous && m != sim::Mistake::kNone) continue;
      sim::SessionOptions o = short_session(p);
      o.mocap.duration_s = 300;
      o.mistake = m;
      const sim::Session s = *sim::synthesize_session(o);
      for (std::size_t i = 1; i < s.frames.size(); ++i)
        ASSERT_GE(s.true_mocap_time_s[i], s.true_mocap_time_s[i - 1]) << sim::pairing_name(p) << " frame " << i;
      if (p == Pairing::kSimultaneous) {
        for (std::size_t i = 0; i < s.frames.size(); ++i) ASSERT_EQ(s.true_mocap_time_s[i], s.frames[i].true_time_s);
      }
      // An extra repetition by the mocap performer is a jump of seconds in the warp.
      double jump = 0;
      for (std::size_t i = 1; i < s.frames.size(); ++i) jump = std::max(jump, s.true_mocap_time_s[i] - s.true_mocap_time_s[i - 1]);
      if (m == sim::Mistake::kRepeat) EXPECT_GT(jump, 4.0) << sim::pairing_name(p);
      else EXPECT_LT(jump, 0.2) << sim::pairing_name(p);
    }
  }
}

TEST(VideoClock, DriftDropsDuplicatesAndJitterAsModelled) {
  sim::VideoClockOptions c;
  c.rate_hz = 29.97;
  c.start_s = 2;
  c.drift_ppm = 200;
  c.jitter_s = 0.002;
  c.drop_probability = 0.02;
  c.duplicate_probability = 0.01;
  const auto frames = sim::deliver_frames(c, 2 + 600, 17);
  int dropped = 0, duplicated = 0;
  double jitter_sq = 0;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const auto& f = frames[i];
    EXPECT_EQ(f.index, static_cast<std::int64_t>(i));
    EXPECT_NEAR(f.true_time_s, 2 + f.capture / (29.97 * (1 + 200e-6)), 1e-9);
    dropped += static_cast<int>(f.dropped_before);
    duplicated += f.duplicate;
    const double nominal_ns = 1e9 + f.capture / 29.97 * 1e9;
    jitter_sq += std::pow((f.stamp_ns - nominal_ns) * 1e-9, 2);
  }
  const double captures = static_cast<double>(frames.back().capture + 1);
  // Within four binomial standard deviations.
  EXPECT_NEAR(dropped / captures, 0.02, 4 * std::sqrt(0.02 * 0.98 / captures));
  EXPECT_NEAR(duplicated / captures, 0.01 * 0.98, 4 * std::sqrt(0.01 / captures));
  EXPECT_NEAR(std::sqrt(jitter_sq / static_cast<double>(frames.size())), 0.002, 0.0002);
  EXPECT_NEAR(frames.back().true_time_s - 2, 600, 1.0 / 29.97 + 1e-6) << "the drifting camera still covers the take";
  EXPECT_FALSE(sim::VideoClockOptions{.jitter_s = 1}.check());
}

// A performer standing still in front of the camera, seen many times: detector statistics
// against the model they are drawn from.
struct StillScene {
  std::vector<sim::FrameScene> scenes;
  double stature = 1.7;
};

StillScene still_scene(double heading_deg, int frames) {
  sim::SessionOptions o = short_session(Pairing::kSimultaneous);
  o.mocap.duration_s = 10;
  o.mocap.start_heading_deg = heading_deg;
  const sim::Session s = *sim::synthesize_session(o);
  StillScene still;
  sim::FrameScene one;
  sim::joints_at(s.mocap.mocap, 0.5, &one.joint_in_world);  // standing, arms down
  one.camera = s.rig.nominal;
  still.scenes.assign(static_cast<std::size_t>(frames), one);
  return still;
}

TEST(DetectorModel, SpreadsMissesAndSwapsMatchTheModel) {
  const StillScene still = still_scene(0, 6000);
  sim::DetectorModel m = sim::DetectorModel::cpm_like();
  m.bias_m = zero_per_joint<Eigen::Vector3d>();
  m.heavy_tail_probability = 0;
  m.outlier_probability = 0;
  m.ghost_start_probability = 0.01;
  const sim::Observation o = sim::observe_scenes(still.scenes, 30, still.stature, m, 5);
  // The person's size in pixels sets the spreads' scale, as in the model.
  const CameraCalibration& cam = still.scenes[0].camera;
  const Eigen::Vector3d pelvis = 0.5 * (still.scenes[0].joint_in_world[static_cast<std::size_t>(index(Joint::kRHip))] +
                                        still.scenes[0].joint_in_world[static_cast<std::size_t>(index(Joint::kLHip))]);
  const double scale = cam.intrinsics.fy_px * still.stature / (cam.cam_from_world * pelvis).z() / m.reference_height_px;
  int swapped_frames = 0;
  for (std::size_t r = 0; r < still.scenes.size(); ++r) swapped_frames += o.swapped[r * 2] || o.swapped[r * 2 + 1];
  for (int j = 0; j < kJointCount; ++j) {
    const Joint joint = joint_at(j);
    const bool swappable = joint == Joint::kLElbow || joint == Joint::kRElbow || joint == Joint::kLWrist || joint == Joint::kRWrist ||
                           joint == Joint::kLKnee || joint == Joint::kRKnee || joint == Joint::kLAnkle || joint == Joint::kRAnkle;
    double sum_sq = 0;
    int n = 0, missed = 0, visible = 0;
    for (std::size_t r = 0; r < still.scenes.size(); ++r) {
      const int row = static_cast<int>(r);
      if (o.hidden[r * kJointCount + static_cast<std::size_t>(j)]) continue;
      if (swappable && (o.swapped[r * 2] || o.swapped[r * 2 + 1])) continue;
      ++visible;
      const Keypoint2& d = o.detected.keypoints[KeypointSequence::at(row, joint)];
      const Keypoint2& t = o.truth.keypoints[KeypointSequence::at(row, joint)];
      if (d.confidence <= 0) { ++missed; continue; }
      sum_sq += std::pow(d.x_px - t.x_px, 2) + std::pow(d.y_px - t.y_px, 2);
      n += 2;
    }
    ASSERT_GT(visible, 1000) << joint_name(joint);
    const double sd = std::sqrt(sum_sq / n), want = m.spread_px[static_cast<std::size_t>(j)] * scale;
    EXPECT_NEAR(sd, want, 4 * want / std::sqrt(2.0 * n)) << joint_name(joint);
    EXPECT_NEAR(static_cast<double>(missed) / visible, m.miss_probability, 4 * std::sqrt(m.miss_probability / visible) + 1e-3)
        << joint_name(joint);
  }
  // Facing the camera: swap bursts start at the base rate; the stationary share of swapped
  // frames of two independent limbs is about 2 p L / (1 + p L).
  const double pl = m.swap_start_probability * m.swap_mean_frames;
  const double share = static_cast<double>(swapped_frames) / static_cast<double>(still.scenes.size());
  EXPECT_GT(share, 0.4 * 2 * pl / (1 + pl));
  EXPECT_LT(share, 2.5 * 2 * pl / (1 + pl));
  EXPECT_FALSE(o.others.empty()) << "second persons appear";
}

TEST(DetectorModel, TheBodyHidesTheFarSideWhenSideOn) {
  const StillScene front = still_scene(0, 1), side = still_scene(90, 1);  // heading 90 faces -x: the right side faces the camera
  sim::DetectorModel m = sim::DetectorModel::cpm_like();
  const sim::Observation a = sim::observe_scenes(front.scenes, 30, 1.7, m, 1), b = sim::observe_scenes(side.scenes, 30, 1.7, m, 1);
  int hidden_front = 0;
  for (int j = 0; j < kJointCount; ++j) hidden_front += a.hidden[static_cast<std::size_t>(j)];
  EXPECT_EQ(hidden_front, 0) << "facing the camera nothing is hidden";
  EXPECT_TRUE(b.hidden[static_cast<std::size_t>(index(Joint::kLHip))]) << "side-on, the far hip is behind the trunk";
  EXPECT_FALSE(b.hidden[static_cast<std::size_t>(index(Joint::kRHip))]);
}

TEST(Session, RecordingHoldsEveryStreamAndTheTruth) {
  const sim::Session s = *sim::synthesize_session(short_session(Pairing::kSimultaneous));
  const auto messages = sim::session_messages(s);
  std::size_t mocap = 0, keypoints = 0, truth = 0;
  std::uint64_t last = 0;
  for (const auto& m : messages) {
    EXPECT_GE(m.log_time_ns, last);
    last = m.log_time_ns;
    Result<Message> decoded = wire::decode(std::span<const std::uint8_t>(reinterpret_cast<const std::uint8_t*>(m.envelope.data()), m.envelope.size()));
    ASSERT_TRUE(decoded) << decoded.status().message();
    if (m.topic == transport::kMocapTopic) ++mocap;
    if (m.topic == transport::kKeypointsTopic) ++keypoints;
    if (m.topic == transport::kTruthTopic) {
      const TruthFrame& t = std::get<TruthFrame>(decoded->payload);
      EXPECT_DOUBLE_EQ(t.mocap_time_s, s.true_mocap_time_s[truth]);
      ++truth;
    }
  }
  EXPECT_EQ(mocap, static_cast<std::size_t>(s.mocap.mocap.frame_count));
  EXPECT_EQ(keypoints, s.frames.size());
  EXPECT_EQ(truth, s.frames.size());
}

TEST(Session, BadOptionsAreRefusedByName) {
  sim::SessionOptions o;
  o.camera.focal_px = -1;
  Result<sim::Session> s = sim::synthesize_session(o);
  ASSERT_FALSE(s);
  EXPECT_NE(s.status().message().find("focal_px"), std::string::npos);
  o = {};
  o.mocap.amplitude = 7;
  s = sim::synthesize_session(o);
  ASSERT_FALSE(s);
  EXPECT_NE(s.status().message().find("mocap performer"), std::string::npos);
}

}  // namespace
}  // namespace mvalign

#include "sim/performer/clip_chain.hpp"
#include "sim/performer/procedural_performer.hpp"

namespace mvalign {
namespace {

TEST(ClipChain, JoinsClipsWithoutJumpsAndKnowsTheirCorrespondence) {
  std::vector<MocapSequence> clips;
  for (std::uint32_t seed : {1u, 2u, 3u}) {
    sim::PerformerOptions o;
    o.duration_s = 8;
    o.seed = seed;
    if (seed == 2) o.rate_hz = 50;  // another rate: resampled on the way in
    clips.push_back(*sim::synthesize_performance(o));
  }
  Result<sim::Performance> p = sim::chain_clips(clips, 0.3);
  ASSERT_TRUE(p) << p.status().message();
  ASSERT_EQ(p->score.size(), 3u);
  EXPECT_NEAR(p->mocap.duration_s(), 24, 0.05);
  double biggest_step = 0;
  for (int f = 1; f < p->mocap.frame_count; ++f)
    for (int j = 0; j < kJointCount; ++j)
      biggest_step = std::max(biggest_step, (p->mocap.pos(f, joint_at(j)) - p->mocap.pos(f - 1, joint_at(j))).norm());
  EXPECT_LT(biggest_step, 0.08) << "no joint jumps at a join [m per frame at 100 Hz]";
  // The same clips chained again correspond clip by clip.
  const sim::Performance q = *sim::chain_clips({clips[0], clips[1], clips[2]}, 0.0);
  EXPECT_NEAR(sim::matching_time(*p, 12.5, q), 12.5, 1e-6);
  EXPECT_FALSE(sim::chain_clips({}));
}

}  // namespace
}  // namespace mvalign
