#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <map>
#include <optional>

#include <unistd.h>

#include <filesystem>

#include "align/online/keypoint_rows.hpp"
#include "align/online/online_aligner.hpp"
#include "align/pipeline/warp_tools.hpp"
#include "formats/load.hpp"
#include "io/wire/envelope_codec.hpp"
#include "sim/session/session.hpp"
#include "sim/session/session_files.hpp"

namespace mvalign {
namespace {

struct OnlineRun {
  std::vector<AlignmentResult> results;    // committed
  std::vector<AlignmentResult> acquiring;  // the "acquiring" results before the first alignment
  sim::Session session;
  int relocalisations = 0, reacquisitions = 0, confirmed_losses = 0;
  bool warp_locked = false;  // at the end
  std::int64_t outside_reference = 0;  // frame_sync: video frames outside the reference's time
  std::vector<std::string> choices;    // the acquisitions' choices (or why they waited), as Status said them
};

// Worker threads as the daemon runs them, in data time: a window step handed out comes back
// `window_delay` keypoint frames later and a camera step `camera_delay` frames later (a busy
// machine), an acquisition `acquire_delay` frames later, or not before frame `stalled_until` if
// handed out after `stalled_from` (the machine froze); frames `overdue_frames` behind the newest go
// out regardless (-1: never).
struct Workers {
  int window_delay = 0, camera_delay = 0;
  int overdue_frames = -1;
  std::int64_t stalled_from = -1, stalled_until = -1;
  int acquire_delay = 0;  // an acquisition comes back this many frames after it was handed out
};

Result<Message> decoded(const recording::RecordedMessage& m) {
  return wire::decode(std::span<const std::uint8_t>(reinterpret_cast<const std::uint8_t*>(m.envelope.data()), m.envelope.size()));
}

enum class Reference { kNone, kInMemory, kFromFile };  // kFromFile: as mvalignd reads it (the session's mocap.c3d: joints from markers)

// The session's mocap as mvalignd reads it from its mocap.c3d.
std::optional<MocapSequence> mocap_from_file(const sim::Session& session) {
  const auto dir = std::filesystem::temp_directory_path() / ("mvalign_online_reference_" + std::to_string(::getpid()));
  sim::SessionFileOptions files;
  files.openpose = files.recording = false;
  EXPECT_TRUE(sim::write_session_files(session, dir, files));
  Result<MocapSequence> m = load_mocap(dir / "mocap.c3d");
  EXPECT_TRUE(m) << m.status().message();
  std::filesystem::remove_all(dir);
  if (!m) return std::nullopt;
  return std::move(*m);
}

// Feeds a session's mocap and keypoint messages in log-time order, as the daemon would.
// With a reference, the mocap is a recorded performance given whole (another take or performer).
// `mocap_delay_s`: the live mocap reaches the aligner this much after the video of its moment.
OnlineRun run_online(const sim::SessionOptions& so, OnlineAlignOptions oo, Reference reference = Reference::kNone,
                     std::optional<Workers> workers = {}, double mocap_delay_s = 0) {
  OnlineRun run{{}, {}, *sim::synthesize_session(so)};
  oo.intrinsics = run.session.rig.nominal.intrinsics;
  oo.video_rate_hz = so.clock.rate_hz;
  oo.external_steps = workers.has_value();
  OnlineAligner online(oo);
  if (reference == Reference::kInMemory) online.set_reference(run.session.mocap.mocap);
  if (reference == Reference::kFromFile)
    if (std::optional<MocapSequence> m = mocap_from_file(run.session)) online.set_reference(std::move(*m));
  std::optional<WindowJob> window;
  std::optional<CameraJob> camera;
  std::optional<AcquireJob> acquisition;
  std::int64_t window_due = 0, camera_due = 0, acquire_due = 0;
  auto keep = [&](std::vector<AlignmentResult> results) {
    for (AlignmentResult& r : results) (r.state == ResultState::kCommitted ? run.results : run.acquiring).push_back(std::move(r));
  };
  auto due = [&](std::int64_t newest, int delay) {
    if (workers->stalled_from >= 0 && newest >= workers->stalled_from && newest < workers->stalled_until) return workers->stalled_until;
    return newest + delay;
  };
  std::vector<recording::RecordedMessage> messages = sim::session_messages(run.session);
  if (mocap_delay_s > 0) {
    for (auto& m : messages)
      if (m.topic == "/mocap") m.log_time_ns += static_cast<std::uint64_t>(mocap_delay_s * 1e9);
    std::stable_sort(messages.begin(), messages.end(), [](const auto& a, const auto& b) { return a.log_time_ns < b.log_time_ns; });
  }
  for (const auto& m : messages) {
    Result<Message> msg = decoded(m);
    if (!msg) continue;
    if (const auto* f = std::get_if<MocapFrame>(&msg->payload)) online.feed_mocap(*f, msg->header.t_ns, msg->header.clock);
    if (const auto* e = std::get_if<SyncEvent>(&msg->payload)) online.feed_sync(*e);
    const auto* k = std::get_if<KeypointFrame>(&msg->payload);
    if (!k) continue;
    keep(online.feed_keypoints(*k));
    if (run.choices.empty() ? !online.acquisition_choice().empty() : online.acquisition_choice() != run.choices.back())
      run.choices.push_back(online.acquisition_choice());
    if (!workers) continue;
    const std::int64_t newest = online.newest_frame();
    for (bool progress = true; progress;) {  // as the daemon's loop: hand back what is done, hand out what is due
      progress = false;
      if (acquisition && newest >= acquire_due) {
        keep(online.apply_acquire(OnlineAligner::solve_acquire(*acquisition)));
        acquisition.reset();
        progress = true;
      }
      if (!acquisition && (acquisition = online.prepare_acquire())) acquire_due = due(newest, workers->acquire_delay), progress = true;
      if (camera && newest >= camera_due) online.apply_camera(OnlineAligner::solve_camera(*camera)), camera.reset(), progress = true;
      if (window && newest >= window_due) keep(online.apply_window(OnlineAligner::solve_window(*window))), window.reset(), progress = true;
      if (!camera && (camera = online.prepare_camera())) camera_due = due(newest, workers->camera_delay), progress = true;
      if (!window && (window = online.prepare_window())) window_due = due(newest, workers->window_delay), progress = true;
    }
    if (workers->overdue_frames >= 0) keep(online.commit_overdue(newest - workers->overdue_frames));
  }
  keep(online.flush());
  run.relocalisations = online.relocalisations();
  run.reacquisitions = online.reacquisitions();
  run.confirmed_losses = online.confirmed_losses();
  run.warp_locked = online.warp_locked();
  run.outside_reference = online.frames_outside_reference();
  return run;
}

struct Errors {
  double spatial_mean_px, temporal_median_ms;
  std::size_t frames;
  double within_2_frames;  // share of committed frames within 2 video frames of the true warp
};

// A result's projected joints against the true 2D joints: adds the distances [px] and their count.
void add_joint_errors(const AlignmentResult& r, const sim::Session& s, double* sum, int* n) {
  const int row = static_cast<int>(r.video_frame_index);  // delivered index = row
  for (int j = 0; j < kJointCount; ++j) {
    const Keypoint2& t = s.seen.truth.keypoints[KeypointSequence::at(row, joint_at(j))];
    const Eigen::Vector2f& p = r.joints[static_cast<std::size_t>(j)].projected_px;
    if (t.confidence > 0 && p.allFinite()) *sum += (p - Eigen::Vector2f(t.x_px, t.y_px)).norm(), ++*n;
  }
}

Errors errors(const OnlineRun& run) {
  std::vector<double> dt;
  double sum = 0;
  int n = 0, within = 0;
  const double frame_ms = 1e3 / run.session.options.clock.rate_hz;
  for (const AlignmentResult& r : run.results) {
    dt.push_back(std::abs(r.mocap_time_s - run.session.true_mocap_time_s[static_cast<std::size_t>(r.video_frame_index)]) * 1e3);
    within += dt.back() <= 2 * frame_ms;
    add_joint_errors(r, run.session, &sum, &n);
  }
  std::sort(dt.begin(), dt.end());
  return {sum / std::max(n, 1), dt.empty() ? 1e9 : dt[dt.size() / 2], run.results.size(),
          static_cast<double>(within) / static_cast<double>(std::max<std::size_t>(run.results.size(), 1))};
}

TEST(OnlineAligner, CommitsEveryFrameOnceInOrderAndMatchesTheTruth) {
  sim::SessionOptions so;
  so.mocap.duration_s = 90;
  const OnlineRun run = run_online(so, {});
  ASSERT_EQ(run.results.size(), run.session.frames.size()) << "one committed result per video frame";
  for (std::size_t i = 0; i < run.results.size(); ++i) {
    EXPECT_EQ(run.results[i].video_frame_index, static_cast<std::int64_t>(i));
    EXPECT_EQ(run.results[i].state, ResultState::kCommitted);
    if (i > 0) {
      EXPECT_GE(run.results[i].mocap_time_s, run.results[i - 1].mocap_time_s);
    }
  }
  const Errors e = errors(run);
  std::printf("  online simultaneous: spatial mean %.2f px, temporal median %.1f ms, within 2 frames %.1f %% over %zu frames, camera relocalised %d, warp reacquired %d, locked %d\n",
              e.spatial_mean_px, e.temporal_median_ms, 100 * e.within_2_frames, e.frames, run.relocalisations, run.reacquisitions, run.warp_locked);
  EXPECT_LT(e.spatial_mean_px, 8.5);
  EXPECT_LT(e.temporal_median_ms, 33.4);
  // Live mocap of the same performance: the warp is a line, and frames are committed on it.
  EXPECT_TRUE(run.warp_locked);
  EXPECT_GT(e.within_2_frames, 0.99) << "without the lock: 0.975 (4.49 px)";
}

// Until the first alignment lands (20 s of video or more, then its solve on a worker: 40 frames here),
// every frame lag_frames old gets an "acquiring" result: its detections, nothing projected.
TEST(OnlineAligner, SaysAcquiringUntilTheFirstAlignment) {
  sim::SessionOptions so;
  so.mocap.duration_s = 40;
  Workers w;
  w.acquire_delay = 40;
  const OnlineRun run = run_online(so, {}, Reference::kNone, w);
  ASSERT_EQ(run.results.size(), run.session.frames.size()) << "and then every frame committed";
  // Frames 0 .. (600 + 40) - 30 at least (an attempt may wait for more video, up to 60 s).
  ASSERT_GE(run.acquiring.size(), static_cast<std::size_t>(20 * 30 + 40 - 30 + 1));
  ASSERT_LE(run.acquiring.size(), static_cast<std::size_t>(60 * 30 + 40 - 30 + 1));
  for (std::size_t i = 0; i < run.acquiring.size(); ++i) {
    const AlignmentResult& r = run.acquiring[i];
    ASSERT_EQ(r.video_frame_index, static_cast<std::int64_t>(i));
    EXPECT_TRUE(std::isnan(r.mocap_time_s));
    const Keypoint2& k = run.session.seen.detected.keypoints[KeypointSequence::at(static_cast<int>(i), Joint::kNeck)];
    const JointAlignment& neck = r.joints[static_cast<std::size_t>(index(Joint::kNeck))];
    EXPECT_TRUE(std::isnan(neck.projected_px.x()));
    EXPECT_FLOAT_EQ(neck.detected_px.x(), k.x_px);
    EXPECT_FLOAT_EQ(neck.confidence, k.confidence);
  }
}

// At 60 fps a window step comes every 1/6 s. With several CCA + DTW alternations per step the
// warp used to stall behind the truth here (from about 32 s on) and never recover.
TEST(OnlineAligner, KeepsTheWarpAt60FramesPerSecond) {
  sim::SessionOptions so;
  so.mocap.duration_s = 90;
  so.clock.rate_hz = 60;
  const OnlineRun run = run_online(so, {});
  ASSERT_EQ(run.results.size(), run.session.frames.size());
  const Errors e = errors(run);
  std::printf("  online simultaneous at 60 fps: spatial mean %.2f px, temporal median %.1f ms, within 2 frames %.1f %%, reacquired %d\n", e.spatial_mean_px,
              e.temporal_median_ms, 100 * e.within_2_frames, run.reacquisitions);
  EXPECT_LT(e.spatial_mean_px, 8.5);
  EXPECT_LT(e.temporal_median_ms, 16.7);
  EXPECT_GT(e.within_2_frames, 0.98) << "without the warp lock: 0.893 (two frames are 33 ms here)";
  EXPECT_EQ(run.reacquisitions, 0);
}

// The same results, frame for frame, whether the steps run at once or on workers that are late.
void expect_same_results(const OnlineRun& a, const OnlineRun& b, const char* what) {
  ASSERT_EQ(a.results.size(), b.results.size()) << what;
  for (std::size_t i = 0; i < a.results.size(); ++i) {
    ASSERT_EQ(a.results[i].video_frame_index, b.results[i].video_frame_index) << what;
    ASSERT_EQ(a.results[i].mocap_time_s, b.results[i].mocap_time_s) << what << ", frame " << i;
    for (int j = 0; j < kJointCount; ++j) {
      const Eigen::Vector2f pa = a.results[i].joints[static_cast<std::size_t>(j)].projected_px, pb = b.results[i].joints[static_cast<std::size_t>(j)].projected_px;
      ASSERT_TRUE(pa == pb || (!pa.allFinite() && !pb.allFinite())) << what << ", frame " << i << ", joint " << j;
    }
  }
}

TEST(OnlineAligner, LateWorkersDelayResultsButDoNotChangeThem) {
  sim::SessionOptions so;
  so.mocap.duration_s = 60;
  const OnlineRun at_once = run_online(so, {});
  ASSERT_EQ(at_once.results.size(), at_once.session.frames.size());
  expect_same_results(at_once, run_online(so, {}, Reference::kNone, Workers{0, 0}), "prompt workers");
  expect_same_results(at_once, run_online(so, {}, Reference::kNone, Workers{7, 25}), "late workers");
  expect_same_results(at_once, run_online(so, {}, Reference::kNone, Workers{0, 0, -1, 900, 1500}), "frozen for 20 s");
  expect_same_results(at_once, run_online(so, {}, Reference::kNone, Workers{3, 10, -1, -1, -1, 240}), "acquisition 8 s late");
  // A caller's deadline commits on the warp as it stands instead of waiting: every frame still
  // goes out once, in order.
  const OnlineRun overdue = run_online(so, {}, Reference::kNone, Workers{1000000, 0, 60});
  ASSERT_EQ(overdue.results.size(), overdue.session.frames.size());
  for (std::size_t i = 0; i < overdue.results.size(); ++i) ASSERT_EQ(overdue.results[i].video_frame_index, static_cast<std::int64_t>(i));
}

// A 90 s session recorded apart: its mocap as the reference, every frame committed once.
struct ApartRun {
  Errors errors;
  int confirmed_losses;
  std::vector<std::string> choices;
};
ApartRun run_recorded_apart(sim::Pairing pairing) {
  sim::SessionOptions so;
  so.pairing = pairing;
  so.mocap.duration_s = 90;
  const OnlineRun run = run_online(so, {}, Reference::kInMemory);
  EXPECT_EQ(run.results.size(), run.session.frames.size());
  EXPECT_FALSE(run.warp_locked) << "a reference performance has its own tempo";
  const Errors e = errors(run);
  std::printf("  online %s: spatial mean %.2f px, temporal median %.1f ms, within 2 frames %.1f %%, reacquired %d, losses confirmed %d\n",
              std::string(sim::pairing_name(pairing)).c_str(), e.spatial_mean_px, e.temporal_median_ms, 100 * e.within_2_frames,
              run.reacquisitions, run.confirmed_losses);
  // Where the residuals rise (another performer holds a pose differently, 61-67 s) and say
  // "lost", the alignment of the video since then confirms the warp: it is never replaced.
  EXPECT_EQ(run.reacquisitions, 0);
  return {e, run.confirmed_losses, run.choices};
}

TEST(OnlineAligner, FollowsAnotherTake) { EXPECT_LT(run_recorded_apart(sim::Pairing::kIntraSubject).errors.spatial_mean_px, 14.0); }

// The tripod is moved 20 degrees round the performer at 45 s: the residuals of the committed
// frames jump, the camera is relocalised from scratch and the rest of the session fits again.
TEST(OnlineAligner, RelocalisesAMovedCamera) {
  sim::SessionOptions so;
  so.mocap.duration_s = 90;
  so.camera.bump_at_s = 45;
  so.camera.bump_deg = 20;
  const OnlineRun run = run_online(so, {});
  ASSERT_EQ(run.results.size(), run.session.frames.size());
  double before = 0, after = 0;
  int n_before = 0, n_after = 0;
  for (const AlignmentResult& r : run.results) {
    const double t = run.session.frames[static_cast<std::size_t>(r.video_frame_index)].true_time_s;
    if (t > 25 && t < 45) add_joint_errors(r, run.session, &before, &n_before);
    if (t > 60) add_joint_errors(r, run.session, &after, &n_after);
  }
  std::printf("  moved camera: relocalised %d, spatial mean 25-45 s %.2f px, after 60 s %.2f px, reacquired %d\n", run.relocalisations,
              before / n_before, after / n_after, run.reacquisitions);
  EXPECT_GE(run.relocalisations, 1);
  EXPECT_LT(after / n_after, 1.5 * before / n_before) << "the moved camera fits about as the first one did (never relocalised: 2.2 x)";
}

// With a sync box the warp is known: the first alignment comes after 5 s (the camera is all it
// fits) and every committed frame shows the mocap moment it was exposed with.
// The video reaches the aligner 3 s before the mocap of its moment (the mocap buffered on its
// way). The window steps' open end squeezed the video beyond the mocap onto the mocap's last
// frame, the lock broke and results projected 1 s old mocap: 46.7 px, temporal median 1572 ms
// through mvalignd. Windows now end where the mocap does, and a result waits for its mocap
// (alignment.mocap_wait_s): as good as with the mocap on time, its results that much later.
TEST(OnlineAligner, VideoAheadOfItsMocapWaitsForIt) {
  sim::SessionOptions so;
  so.mocap.duration_s = 60;
  const OnlineRun on_time = run_online(so, {});
  const OnlineRun late = run_online(so, {}, Reference::kNone, {}, 3.0);
  ASSERT_EQ(late.results.size(), late.session.frames.size());
  const Errors a = errors(on_time), b = errors(late);
  std::printf("  mocap 3 s behind its video: spatial mean %.2f px, temporal median %.2f ms (on time: %.2f px, %.2f ms), lock %d\n",
              b.spatial_mean_px, b.temporal_median_ms, a.spatial_mean_px, a.temporal_median_ms, late.warp_locked);
  EXPECT_LT(b.spatial_mean_px, a.spatial_mean_px + 1.0);
  EXPECT_LT(b.temporal_median_ms, a.temporal_median_ms + 5.0);
  EXPECT_TRUE(late.warp_locked);
}

// The live mocap stops for good at 30 s while the video goes on: results wait for mocap that
// will not come for alignment.mocap_wait_s beyond the lag, then go out on the newest mocap held.
TEST(OnlineAligner, ResultsGoOnWhenTheMocapStops) {
  sim::SessionOptions so;
  so.mocap.duration_s = 60;
  sim::Session s = *sim::synthesize_session(so);
  OnlineAlignOptions oo;
  oo.intrinsics = s.rig.nominal.intrinsics;
  oo.video_rate_hz = so.clock.rate_hz;
  OnlineAligner online(oo);
  const std::vector<recording::RecordedMessage> messages = sim::session_messages(s);
  const std::uint64_t stop_ns = messages.front().log_time_ns + 30'000'000'000ULL;
  std::int64_t newest_out = -1, most_behind = 0, after_stop = 0;
  for (const auto& m : messages) {
    if (m.topic == "/mocap" && m.log_time_ns > stop_ns) continue;
    Result<Message> msg = decoded(m);
    if (const auto* f = std::get_if<MocapFrame>(&msg->payload)) online.feed_mocap(*f, msg->header.t_ns, msg->header.clock);
    const auto* k = std::get_if<KeypointFrame>(&msg->payload);
    if (!k) continue;
    for (const AlignmentResult& r : online.feed_keypoints(*k)) {
      if (r.state != ResultState::kCommitted) continue;
      newest_out = std::max(newest_out, r.video_frame_index);
      after_stop += m.log_time_ns > stop_ns;
    }
    if (newest_out >= 0) most_behind = std::max(most_behind, online.newest_frame() - newest_out);
  }
  const auto wait_frames = static_cast<std::int64_t>(oo.mocap_wait_s * oo.video_rate_hz);
  std::printf("  mocap stopped at 30 s: results at most %lld frames behind the newest (lag %d + wait %lld), %lld went out after the stop\n",
              static_cast<long long>(most_behind), oo.lag_frames, static_cast<long long>(wait_frames), static_cast<long long>(after_stop));
  EXPECT_LE(most_behind, oo.lag_frames + wait_frames + 2 * oo.step_frames) << "the results never stopped";
  EXPECT_GT(most_behind, oo.lag_frames + wait_frames / 2) << "they waited for the mocap first";
  EXPECT_GT(after_stop, 500) << "most of the 30 s of video after the stop was committed before the end";
}

TEST(OnlineAligner, TakesTheWarpFromASyncBox) {
  sim::SessionOptions so;
  so.mocap.duration_s = 60;
  so.sync_box = true;
  so.clock.drift_ppm = 80;  // the camera's own clock drifts: the box's edges do not care
  const OnlineRun run = run_online(so, {});
  ASSERT_EQ(run.results.size(), run.session.frames.size());
  const Errors e = errors(run);
  std::printf("  online with a sync box: spatial mean %.2f px, temporal median %.2f ms\n", e.spatial_mean_px, e.temporal_median_ms);
  EXPECT_LT(e.temporal_median_ms, 0.5) << "the box's microsecond timestamps, not a frame's 33 ms";
  EXPECT_LT(e.spatial_mean_px, 8.5);
  EXPECT_DOUBLE_EQ(run.results.back().temporal_confidence, 1.0);
}

// Frame-synchronised recordings without a sync box (one trigger started both): video frame i at
// the reference's start + offset + i / rate. `video_s` of video, the camera alone to fit.
OnlineRun run_frame_synced(double video_s, double later_s = 0) {
  sim::SessionOptions so;
  so.mocap.duration_s = std::max(10.0, video_s + 4);  // the video starts 3 s into the mocap
  so.clock.duration_s = video_s;
  so.clock.drift_ppm = so.clock.jitter_s = so.clock.drop_probability = so.clock.duplicate_probability = 0;
  const sim::Session session = *sim::synthesize_session(so);
  OnlineAlignOptions oo;
  oo.frame_sync = true;
  oo.frame_sync_offset_s = session.true_mocap_time_s.front() - session.mocap.mocap.start_time_s + later_s;
  return run_online(so, oo, Reference::kInMemory);
}

TEST(OnlineAligner, TakesTheWarpFromFrameSyncAgainstAReference) {
  const OnlineRun run = run_frame_synced(40);
  ASSERT_EQ(run.results.size(), run.session.frames.size());
  const Errors e = errors(run);
  std::printf("  online, frame-synchronised: spatial mean %.2f px, temporal median %.3f ms\n", e.spatial_mean_px, e.temporal_median_ms);
  EXPECT_LT(e.temporal_median_ms, 0.5) << "the frame's own time, not a warp's estimate";
  EXPECT_LT(e.spatial_mean_px, 8.5);
  EXPECT_EQ(run.reacquisitions, 0);
}

TEST(OnlineAligner, AFrameSynchronisedClipOfUnderTwoSecondsIsAlignedAtItsEnd) {
  const OnlineRun run = run_frame_synced(1.7);
  ASSERT_GT(run.session.frames.size(), 40u);
  ASSERT_EQ(run.results.size(), run.session.frames.size()) << "too short for head height; the end of input aligns it with its known timing";
  const Errors e = errors(run);
  std::printf("  online, frame-synchronised 1.7 s clip: spatial mean %.2f px, temporal median %.3f ms\n", e.spatial_mean_px, e.temporal_median_ms);
  EXPECT_LT(e.temporal_median_ms, 0.5);
  EXPECT_LT(e.spatial_mean_px, 12.0);
}

TEST(OnlineAligner, CountsTheFrameSynchronisedFramesBeyondTheReference) {
  const double later_s = 10;  // a wrong offset: the video's last seconds fall after the mocap's end
  const OnlineRun run = run_frame_synced(10, later_s);
  const MocapSequence& m = run.session.mocap.mocap;
  const double end_s = m.start_time_s + (m.frame_count - 1) / m.rate_hz;
  std::int64_t beyond = 0;
  for (std::size_t i = 0; i < run.session.frames.size(); ++i)
    beyond += run.session.true_mocap_time_s.front() + later_s + static_cast<double>(i) / run.session.options.clock.rate_hz > end_s + 1e-6;
  ASSERT_GT(beyond, 0);
  EXPECT_EQ(run.outside_reference, beyond);
  EXPECT_EQ(run_frame_synced(10).outside_reference, 0);
}

// Another performer, 8 % faster: the first 20-45 s of video are aligned seconds wrong (the camera
// fits a quarter of the joints), and the frames committed from them were 2 s off. The first
// alignment now waits for one that fits (60 s here).
TEST(OnlineAligner, WaitsForAFirstAlignmentThatFitsAnotherPerformer) {
  const ApartRun run = run_recorded_apart(sim::Pairing::kInterSubject);
  const Errors& e = run.errors;
  ASSERT_FALSE(run.choices.empty());
  for (const std::string& c : run.choices) std::printf("  %s\n", c.c_str());
  EXPECT_TRUE(std::any_of(run.choices.begin(), run.choices.end(), [](const std::string& c) {
    return c.find("waiting for more video: the camera fits") != std::string::npos && c.find("< alignment.min_inliers 50%") != std::string::npos;
  })) << "Status says why it waits";
  EXPECT_GE(run.confirmed_losses, 1) << "the residuals rise at 61 s";
  EXPECT_LT(e.spatial_mean_px, 18.0) << "offline: 14.5 px; taking the first 20 s: 28.1 px";
  EXPECT_LT(e.temporal_median_ms, 50.0) << "taking the first 20 s: 72 ms";
}

// The reference read from its file as mvalignd reads it, and a 2 s lag: the residuals rise at
// 61 s, and the alignment of the 20 s since then (another performer: it can go wrong) put the
// warp 3 s ahead; the last 4 s were committed on it (19.3 px). It fits no better than the warp in
// use, which stands.
TEST(OnlineAligner, KeepsTheWarpWhenAReacquisitionFitsNoBetter) {
  sim::SessionOptions so;
  so.pairing = sim::Pairing::kInterSubject;
  so.mocap.duration_s = 90;
  OnlineAlignOptions oo;
  oo.lag_frames = 60;
  const OnlineRun run = run_online(so, oo, Reference::kFromFile);
  ASSERT_EQ(run.results.size(), run.session.frames.size());
  const Errors e = errors(run);
  std::printf("  online inter, 2 s lag: spatial mean %.2f px, within 2 frames %.1f %%, reacquired %d, losses confirmed %d\n", e.spatial_mean_px,
              100 * e.within_2_frames, run.reacquisitions, run.confirmed_losses);
  EXPECT_EQ(run.reacquisitions, 0);
  EXPECT_GE(run.confirmed_losses, 1);
  EXPECT_LT(e.spatial_mean_px, 16.5);
}

TEST(OnlineAligner, MemoryStaysBoundedOnALongStream) {
  sim::SessionOptions so;
  so.mocap.duration_s = 300;
  OnlineAlignOptions oo;
  oo.mocap_keep_s = 30;
  oo.camera_history_s = 10;
  sim::Session s = *sim::synthesize_session(so);
  oo.intrinsics = s.rig.nominal.intrinsics;
  OnlineAligner online(oo);
  std::size_t max_mocap = 0, max_rows = 0, committed = 0;
  for (const auto& m : sim::session_messages(s)) {
    Result<Message> msg = decoded(m);
    if (const auto* f = std::get_if<MocapFrame>(&msg->payload)) online.feed_mocap(*f, msg->header.t_ns, msg->header.clock);
    if (const auto* k = std::get_if<KeypointFrame>(&msg->payload))
      for (const AlignmentResult& r : online.feed_keypoints(*k)) committed += r.state == ResultState::kCommitted;
    max_mocap = std::max(max_mocap, online.mocap_frames());
    max_rows = std::max(max_rows, online.video_rows());
  }
  EXPECT_GT(committed, 8000u);
  EXPECT_LE(max_mocap, static_cast<std::size_t>((30 + 10) * 100 + 1));
  // Video rows: a window and a camera refresh's history behind the committed frame (live mocap:
  // no second look's span is kept).
  EXPECT_LE(max_rows, static_cast<std::size_t>((10 + 10) * 30 + 300 + oo.lag_frames + 1));
}

// The video jumps back: after frame 1500 it shows what it showed 10 s earlier (an edit, or a
// performer repeating a passage), with the frame numbers running on. The warp cannot follow a
// jump beyond its band, the residuals say it is lost, and the video since then is aligned afresh.
TEST(OnlineAligner, AcquiresAgainWhenLost) {
  sim::SessionOptions so;
  so.mocap.duration_s = 120;
  sim::Session s = *sim::synthesize_session(so);
  OnlineAlignOptions oo;
  oo.intrinsics = s.rig.nominal.intrinsics;
  OnlineAligner online(oo);
  constexpr std::int64_t kCut = 1500, kSkip = -300;
  std::vector<AlignmentResult> results;
  std::map<std::int64_t, KeypointFrame> frames;
  std::vector<Message> messages;
  for (const auto& m : sim::session_messages(s))
    messages.push_back(*decoded(m));
  for (const Message& m : messages)
    if (const auto* k = std::get_if<KeypointFrame>(&m.payload)) frames[k->video_frame_index] = *k;
  for (const Message& m : messages) {
    if (const auto* f = std::get_if<MocapFrame>(&m.payload)) online.feed_mocap(*f);
    const auto* k = std::get_if<KeypointFrame>(&m.payload);
    if (!k) continue;
    KeypointFrame shown = *k;
    if (k->video_frame_index >= kCut) shown.persons = frames[k->video_frame_index + kSkip].persons;
    for (AlignmentResult& r : online.feed_keypoints(shown))
      if (r.state == ResultState::kCommitted) results.push_back(std::move(r));
  }
  EXPECT_GE(online.reacquisitions(), 1);
  // Well after the jump, the warp is right again (true time: that of the frame shown).
  std::vector<double> late;
  for (const AlignmentResult& r : results)
    if (r.video_frame_index > kCut + 600)
      late.push_back(std::abs(r.mocap_time_s - s.true_mocap_time_s[static_cast<std::size_t>(r.video_frame_index + kSkip)]));
  ASSERT_GT(late.size(), 300u);
  std::sort(late.begin(), late.end());
  EXPECT_LT(late[late.size() / 2], 0.05) << "[s]";
}

// A first alignment whose newest seconds fit far worse than the rest waits for the video after
// them: there the warp's open end is a guess, and tracking would go on from it. The session: a
// form done once more in the video by another take (seed 2), the reference a file. Its attempt
// at 45 s held its last 8 s about 5 s behind (53 px there against 14 px over all); taken, the
// windows tracked from there, 19 s at a wrong place.
TEST(OnlineAligner, AFirstAlignmentWhoseNewestSecondsDoNotFitWaits) {
  sim::SessionOptions so;
  so.mocap.duration_s = 90;
  so.pairing = sim::Pairing::kIntraSubject;
  so.mistake = sim::Mistake::kRepeat;
  so.mistake_by_video = true;
  so.seed = so.mocap.seed = 2;
  const OnlineRun run = run_online(so, {}, Reference::kFromFile);
  const auto waited = std::find_if(run.choices.begin(), run.choices.end(), [](const std::string& c) { return c.find("its newest 5 s fit") != std::string::npos; });
  ASSERT_NE(waited, run.choices.end()) << "an attempt waits on its newest seconds";
  std::printf("  %s\n  then: %s\n", waited->c_str(), std::next(waited) != run.choices.end() ? std::next(waited)->c_str() : "");
  // The longest run of committed frames more than 0.5 s from the true warp.
  double longest_s = 0, run_s = 0;
  for (const AlignmentResult& r : run.results) {
    const bool wrong = std::abs(r.mocap_time_s - run.session.true_mocap_time_s[static_cast<std::size_t>(r.video_frame_index)]) > 0.5;
    run_s = wrong ? run_s + 1 / so.clock.rate_hz : 0;
    longest_s = std::max(longest_s, run_s);
  }
  const Errors e = errors(run);
  std::printf("  form done twice in the video, seed 2: spatial mean %.2f px, temporal median %.1f ms, longest wrong %.1f s\n", e.spatial_mean_px,
              e.temporal_median_ms, longest_s);
  EXPECT_LT(longest_s, 10.0);
  EXPECT_LT(e.spatial_mean_px, 15.0);
}

// A second look after a loss, on a routine performed twice by another performer: the video
// since the loss alone (20 s) may fit the other repetition; the newest 60 s through the loss
// outlast one repetition (about 64 s here) and fit only the right place. The look takes the one
// of the two that fits the video since the loss better.
TEST(OnlineAligner, ASecondLookTakesTheSpanThatOutlastsARepeatedRoutine) {
  sim::SessionOptions so;
  so.mocap.duration_s = 60;
  so.mocap.repetitions = 2;
  so.pairing = sim::Pairing::kInterSubject;
  const sim::Session s = *sim::synthesize_session(so);
  const OnlineAlignOptions oo;
  const int rate = static_cast<int>(so.clock.rate_hz), first = 20 * rate, rows = 60 * rate;
  AcquireJob job;
  job.again = job.accept_any = true;  // as a reacquisition
  job.mocap = s.mocap.mocap;
  job.video = rows_of(s.seen.detected, first, rows);
  job.video_rate_hz = so.clock.rate_hz;
  job.intrinsics = s.rig.nominal.intrinsics;
  job.align = oo.acquire;
  job.ambiguous_fit_ratio = oo.ambiguous_fit_ratio;
  job.ambiguous_apart_s = oo.ambiguous_apart_s;
  auto median_error_s = [&](const AcquireSolution& a, int row0) {
    std::vector<double> e;
    for (std::size_t i = 0; i < a.record->frames.size(); ++i)
      e.push_back(std::abs(a.record->frames[i].mocap_time_s - s.true_mocap_time_s[static_cast<std::size_t>(first + row0) + i]));
    return median_of(e);
  };
  // The video since the loss alone.
  AcquireJob tail = job;
  tail.video = rows_of(job.video, 40 * rate, 20 * rate);
  const AcquireSolution alone = OnlineAligner::solve_acquire(tail);
  ASSERT_TRUE(alone.record) << alone.choice;
  job.tail_row = 40 * rate;
  const AcquireSolution look = OnlineAligner::solve_acquire(job);
  ASSERT_TRUE(look.record) << look.choice;
  const double alone_s = median_error_s(alone, 40 * rate), look_s = median_error_s(look, look.first_row);
  std::printf("  second look: the last 20 s alone %.2f s off, the look (%s) %.3f s off: %s\n", alone_s,
              look.first_row == 0 ? "the 60 s span" : "the 20 s alone", look_s, look.choice.c_str());
  EXPECT_LT(look_s, 0.1);
  EXPECT_LE(look_s, alone_s + 1e-9);
}

// The routine done twice, recorded together (seed 2), against its reference file: the first 20 s
// of video have their right repetition's start in a head-height peak 2.3 s off, which screens
// 2.2 x behind a coarse CTW warp at the other repetition. The first alignment runs the best start
// at another place within acquire_rival_screen_ratio of the best screen, and the final fits tell
// the two apart.
TEST(OnlineAligner, AFirstAlignmentRunsARivalPlaceThatScreenedWorse) {
  sim::SessionOptions so;
  so.mocap.duration_s = 60;
  so.mocap.repetitions = 2;
  so.seed = so.mocap.seed = 2;  // as mvalign-sim synth --seed 2
  OnlineAlignOptions narrow;
  narrow.acquire_rival_screen_ratio = 1.6;
  const OnlineRun before = run_online(so, narrow, Reference::kFromFile), after = run_online(so, {}, Reference::kFromFile);
  const Errors e_before = errors(before), e_after = errors(after);
  auto say = [](double ratio, const Errors& e, const OnlineRun& r) {
    std::printf("  rival within %.1f x: %.2f px, temporal median %.1f ms; %s\n", ratio, e.spatial_mean_px, e.temporal_median_ms,
                r.choices.empty() ? "" : r.choices.back().c_str());
  };
  say(narrow.acquire_rival_screen_ratio, e_before, before);
  say(OnlineAlignOptions{}.acquire_rival_screen_ratio, e_after, after);
  EXPECT_LT(e_after.temporal_median_ms, 10);
  EXPECT_LE(e_after.spatial_mean_px, e_before.spatial_mean_px);
}

// A detector that labels the legs (or arms) the other way round for 1.5 s now and then, as
// MediaPipe does on a body seen side-on, with a heavier tail: the window steps' CTW follows the
// tempo it was sampled at through them and runs off. The windows' limb labels from the mocap and
// their open end tried on lines (the joints' own fit) keep it; each alone does part of it.
// Another take against its reference file.
TEST(OnlineAligner, ADetectorsSwappedLegsDoNotRunTheWarpOff) {
  sim::SessionOptions so;
  so.mocap.duration_s = 90;
  so.pairing = sim::Pairing::kIntraSubject;
  so.detector.swap_start_probability = 0.01;
  so.detector.swap_mean_frames = 45;
  so.detector.heavy_tail_probability = 0.1;
  OnlineAlignOptions plain;
  plain.limb_swap_ratio = 0;
  plain.open_end_tempo_ratio = 0;
  OnlineAlignOptions labels = plain, lines = plain;
  labels.limb_swap_ratio = OnlineAlignOptions{}.limb_swap_ratio;
  lines.open_end_tempo_ratio = OnlineAlignOptions{}.open_end_tempo_ratio;
  const Errors before = errors(run_online(so, plain, Reference::kFromFile)), after = errors(run_online(so, {}, Reference::kFromFile));
  const Errors labels_only = errors(run_online(so, labels, Reference::kFromFile)), lines_only = errors(run_online(so, lines, Reference::kFromFile));
  auto say = [](const char* what, const Errors& e) {
    std::printf("  %s: %.2f px, temporal median %.1f ms, %.1f%% within 2 frames\n", what, e.spatial_mean_px, e.temporal_median_ms, 100 * e.within_2_frames);
  };
  say("neither", before);
  say("limb labels only", labels_only);
  say("open end on lines only", lines_only);
  say("both (the defaults)", after);
  EXPECT_LT(after.spatial_mean_px, 0.7 * before.spatial_mean_px);
  EXPECT_GT(after.within_2_frames, 0.9);
  EXPECT_LT(after.spatial_mean_px, 12.0);
}

TEST(OnlineAligner, AnInputShorterThanTheAcquisitionIsAlignedAtItsEnd) {
  sim::SessionOptions so;
  so.mocap.duration_s = 12;  // about 9 s of video: less than acquire_s
  const OnlineRun run = run_online(so, {});
  EXPECT_EQ(run.results.size(), run.session.frames.size()) << "flush aligns what arrived";
}

TEST(OnlineAligner, BadOptionsAreRefused) {
  OnlineAlignOptions o;
  EXPECT_FALSE(o.check()) << "no image size";
  o.intrinsics.width_px = 1920;
  o.intrinsics.height_px = 1080;
  EXPECT_TRUE(o.check());
  o.lag_frames = 0;
  EXPECT_FALSE(o.check());
  OnlineAlignOptions newest = o;
  newest.lag_frames = 60;
  EXPECT_TRUE(newest.check());
  newest.newest_fit_ratio = 0.5;
  const Status refused = newest.check();
  EXPECT_FALSE(refused);
  EXPECT_NE(refused.message().find("alignment.newest_fit_ratio"), std::string::npos) << refused.message();
  OnlineAlignOptions span = newest;
  span.newest_fit_ratio = 2;
  span.reacquire_span_s = -1;
  EXPECT_FALSE(span.check());
  for (auto [limb, open_end] : {std::pair{1.0, 2.0}, std::pair{-0.1, 2.0}, std::pair{0.5, 5.0}, std::pair{0.5, -1.0}}) {
    OnlineAlignOptions window = newest;
    window.newest_fit_ratio = 2;
    window.limb_swap_ratio = limb;
    window.open_end_tempo_ratio = open_end;
    const Status bad = window.check();
    EXPECT_FALSE(bad) << limb << " " << open_end;
    EXPECT_NE(bad.message().find(limb == 0.5 ? "alignment.open_end_tempo_ratio" : "alignment.limb_swap_ratio"), std::string::npos) << bad.message();
  }
}

}  // namespace
}  // namespace mvalign
