// Benchmarks of the alignment engine (figures go to the README's performance table):
//   pipeline [offline.KEY=VALUE ...]
//             the whole offline method on a 5-minute session: 30,000 mocap frames at 100 Hz,
//             9,000 video frames at 30 fps (issue: <= 5 s on one core, <= 500 MB peak; issue 16:
//             <= 2 s), with options as `mvalign align --set` takes them
//   dtw       the banded DTW kernel on 24-dimensional frames [cells/s]
//   clean     Kalman + RTS cleaning of 9,000 frames x 14 joints
//   ctw       one CCA + DTW iteration at 9,000 frames (peer: tslearn.metrics.ctw_path)
//   camera    MCMC against cv::solvePnPRansac (and EPnP) on inter-subject pairs: the mocap of one
//             performer at the true warp, the CPM-like detections of another, 10 seeded sessions;
//             judged by how far the projected mocap (with the per-frame offset) lands from the
//             video performer's true joints
//   led       the sync box LED code reader (mvalignd runs it on every keypoint frame that carries
//             an LED level): a region without the code (a full search of the code's 32767 phases
//             every 30 frames) and one with it (read once, then held)
// Usage: mvalign_bench [pipeline|dtw|clean|ctw|camera|led|all] | dtw-file PATH. Single-threaded by construction.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <random>
#include <string>

#include "align/clean/keypoint_cleaner.hpp"
#include "align/online/led_code_reader.hpp"
#include "align/options_table.hpp"
#include "align/pipeline/offline_aligner.hpp"
#include "align/temporal/dtw.hpp"
#include "formats/settings_file.hpp"
#include "sim/camera/observe.hpp"
#include "sim/performer/procedural_performer.hpp"
#include "sim/session/session.hpp"
#include "align/spatial/camera_pose.hpp"

#include "bench_util.hpp"

using namespace mvalign;
using bench::Clock;
using bench::peak_rss_mb;
using bench::seconds_since;

namespace {


struct Session {
  MocapSequence mocap;
  sim::Observation seen;
  CameraCalibration camera;
  std::vector<double> true_mocap_time;
};

Session five_minutes() {
  Session s;
  sim::PerformerOptions po;
  po.duration_s = 300;
  po.seed = 11;
  s.mocap = *sim::synthesize_performance(po);
  s.camera = sim::look_at({1280, 720, 1000, 1000, 640, 360, {-0.05, 0.01, 0, 0, 0}}, {1.0, -5.5, 1.3}, {0, 0, 0.9});
  std::vector<double> t;
  for (int v = 0; v < 9000; ++v) t.push_back(v / 30.0 + 0.05 * std::sin(v / 300.0));
  s.seen = sim::observe(s.mocap, s.camera, t, 30.0, sim::DetectorModel::simple(), 12);
  s.true_mocap_time = t;
  return s;
}

// `overrides`: offline.KEY=VALUE, as `mvalign align --set` (an option's cost, measured in one run).
void bench_pipeline(const std::vector<std::string>& overrides) {
  OfflineAlignOptions options;
  SettingsTable settings;
  bind_offline_options(&settings, "offline", &options);
  if (const Status st = apply_settings(settings, "", overrides); !st) {
    std::fprintf(stderr, "mvalign_bench pipeline: %s\n", st.message().c_str());
    std::exit(2);
  }
  const Session s = five_minutes();
  const double rss_before = peak_rss_mb();
  AlignInput in{&s.mocap, &s.seen.detected, 30.0, s.camera.intrinsics, std::nullopt};
  const auto t0 = Clock::now();
  std::string last_stage = "start";
  double last_t = 0;
  std::string stages;
  options.progress = [&](const std::string& stage, double) {
    const double now = seconds_since(t0);
    char b[128];
    std::snprintf(b, sizeof b, "%s %.2f s; ", last_stage.c_str(), now - last_t);
    stages += b;
    last_stage = stage;
    last_t = now;
  };
  Result<AlignmentRecord> rec = align_offline(in, options);
  const double dt = seconds_since(t0);
  if (!rec) {
    std::printf("pipeline: FAILED: %s\n", rec.status().message().c_str());
    return;
  }
  std::printf("pipeline  5-min session (%d mocap frames, %d video frames): %.2f s, peak RSS %.0f MB (%.0f MB before the run), %zu rounds\n",
              s.mocap.frame_count, s.seen.detected.frame_count(), dt, peak_rss_mb(), rss_before, rec->history.size());
  std::printf("          stages: %s\n", stages.c_str());
  std::vector<double> dt_ms, dx;
  for (std::size_t r = 0; r < rec->frames.size(); ++r) {
    dt_ms.push_back(std::abs(rec->frames[r].mocap_time_s - s.true_mocap_time[r]) * 1e3);
    for (int j = 0; j < kJointCount; ++j) {
      const Keypoint2& k = s.seen.truth.keypoints[KeypointSequence::at(static_cast<int>(r), joint_at(j))];
      if (k.confidence > 0) dx.push_back((rec->frames[r].projected_px[static_cast<std::size_t>(j)] - Eigen::Vector2d(k.x_px, k.y_px)).norm());
    }
  }
  std::nth_element(dt_ms.begin(), dt_ms.begin() + static_cast<long>(dt_ms.size() / 2), dt_ms.end());
  double mean_px = 0;
  for (double d : dx) mean_px += d;
  std::printf("          accuracy: temporal median %.1f ms, spatial mean %.2f px\n", dt_ms[dt_ms.size() / 2], mean_px / static_cast<double>(dx.size()));
}

void bench_dtw() {
  std::mt19937 rng(1);
  std::normal_distribution<double> g(0, 1);
  const int n = 2000, m = 2000, d = 24;
  RowMatrixXd X(n, d), Y(m, d);
  for (int i = 0; i < n; ++i)
    for (int k = 0; k < d; ++k) X(i, k) = g(rng);
  for (int i = 0; i < m; ++i)
    for (int k = 0; k < d; ++k) Y(i, k) = g(rng);
  const auto t0 = Clock::now();
  int reps = 0;
  std::int64_t cells = 0;
  double sink = 0;
  while (seconds_since(t0) < 2.0) {
    Result<DtwResult> r = dtw(X, Y);
    cells += r->cells;
    sink += r->distance;
    ++reps;
  }
  const double dt = seconds_since(t0);
  std::printf("dtw       full %dx%d, %d dims, with path: %.3g cells/s (%d runs, checksum %.6g)\n", n, m, d, cells / dt, reps, sink / reps);
}

// Same data as the peer (tests/bench/peers.py writes it): int64 n, m, d, then X and Y as float64.
void bench_dtw_file(const char* path) {
  std::FILE* f = std::fopen(path, "rb");
  if (!f) { std::printf("dtw-file: cannot open %s\n", path); return; }
  std::int64_t dims[3];
  if (std::fread(dims, sizeof dims, 1, f) != 1 || dims[0] <= 0 || dims[1] <= 0 || dims[2] <= 0 || dims[0] > 100000 ||
      dims[1] > 100000 || dims[2] > 1000) {
    std::printf("dtw-file: bad header\n");
    std::fclose(f);
    return;
  }
  RowMatrixXd X(dims[0], dims[2]), Y(dims[1], dims[2]);
  const bool ok = std::fread(X.data(), sizeof(double), static_cast<std::size_t>(X.size()), f) == static_cast<std::size_t>(X.size()) &&
                  std::fread(Y.data(), sizeof(double), static_cast<std::size_t>(Y.size()), f) == static_cast<std::size_t>(Y.size());
  std::fclose(f);
  if (!ok) { std::printf("dtw-file: truncated\n"); return; }
  const auto t0 = Clock::now();
  int reps = 0;
  Result<DtwResult> r = dtw(X, Y);
  for (reps = 1; seconds_since(t0) < 2.0; ++reps) r = dtw(X, Y);
  const double dt = seconds_since(t0) / reps;
  std::printf("dtw-file  %lldx%lld, %lld dims, with path: %.4f s -> %.3g cells/s, distance (sum of squares) %.6f, sqrt %.6f\n",
              static_cast<long long>(dims[0]), static_cast<long long>(dims[1]), static_cast<long long>(dims[2]), dt,
              static_cast<double>(X.rows() * Y.rows()) / dt, r->distance, std::sqrt(r->distance));
}

// One CCA + DTW iteration of CTW at 9,000 frames on both sides, full band (as tslearn's ctw_path).
void bench_ctw() {
  std::mt19937 rng(3);
  std::normal_distribution<double> g(0, 1);
  const int n = 9000, d = 28;
  RowMatrixXd X(n, d), Y(n, d);
  double b0 = 0, b1 = 0;
  for (int i = 0; i < n; ++i) {
    b0 += g(rng);
    b1 += g(rng);
    X(i, 0) = b0; X(i, 1) = b1;
    Y(i, 0) = 0.5 * b0 - b1; Y(i, 1) = b0 + 0.3 * b1;
    for (int k = 2; k < d; ++k) { X(i, k) = g(rng); Y(i, k) = g(rng); }
  }
  CtwOptions o;
  o.max_iterations = 1;
  const double rss0 = peak_rss_mb();
  const auto t0 = Clock::now();
  Result<CtwResult> r = ctw(X, Y, o);
  const double dt = seconds_since(t0);
  std::printf("ctw       one CCA + DTW iteration, 9000 x 9000 frames, %d dims, full band: %.2f s, peak RSS %.0f MB (%.0f MB before)%s\n", d, dt,
              peak_rss_mb(), rss0, r ? "" : " FAILED");
}

void bench_clean() {
  const Session s = five_minutes();
  const auto t0 = Clock::now();
  int reps = 0;
  while (seconds_since(t0) < 1.0) {
    Result<CleanedKeypoints> c = clean_keypoints(s.seen.detected);
    if (!c) return;
    ++reps;
  }
  std::printf("clean     Kalman + RTS, 9000 frames x 14 joints: %.2f ms\n", 1e3 * seconds_since(t0) / reps);
}

void bench_led() {
  std::mt19937 rng(1);
  std::normal_distribution<float> noise(0.f, 5.f);
  std::bernoulli_distribution coin(0.5);
  constexpr int kFrames = 3000;
  const LedCodeReaderOptions o;
  LedCodeReader flicker(o), code(o);
  auto t0 = Clock::now();
  for (int f = 0; f < kFrames; ++f) flicker.feed(f, (coin(rng) ? 150.f : 60.f) + noise(rng));
  const double flicker_s = seconds_since(t0);
  t0 = Clock::now();
  for (int f = 0; f < kFrames; ++f) code.feed(f, (led_code_bit(f + 777) ? 150.f : 60.f) + noise(rng));
  const double code_s = seconds_since(t0);
  // searches: every 8 frames from min_frames until the window is full, then every 30
  const int searches = (o.window_frames - o.min_frames) / 8 + 1 + (kFrames - o.window_frames) / 30;
  std::printf("led       LED code reader, %d frames: no code %.3f ms a frame (%d searches, %.2f ms each); the code (%s) %.4f ms a frame\n",
              kFrames, 1e3 * flicker_s / kFrames, searches, 1e3 * flicker_s / searches, code.phase() ? "read" : "NOT read",
              1e3 * code_s / kFrames);
}

}  // namespace

// Mean distance [px] of the projected mocap joints, shifted by each frame's median offset to the
// detections, from the video performer's true joints.
double corrected_error(const sim::Session& s, const CameraCalibration& cam, const std::vector<int>& rows) {
  double sum = 0;
  int n = 0;
  for (int r : rows) {
    std::array<Eigen::Vector3d, kJointCount> joints;
    sim::joints_at(s.mocap.mocap, s.true_mocap_time_s[static_cast<std::size_t>(r)], &joints);
    std::array<Eigen::Vector2d, kJointCount> px;
    std::array<bool, kJointCount> ok{};
    std::vector<double> dx, dy;
    for (int j = 0; j < kJointCount; ++j) {
      const auto k = static_cast<std::size_t>(j);
      ok[k] = project(cam, joints[k], &px[k]);
      const Keypoint2& d = s.seen.detected.keypoints[KeypointSequence::at(r, joint_at(j))];
      if (ok[k] && d.confidence > 0.3) dx.push_back(d.x_px - px[k].x()), dy.push_back(d.y_px - px[k].y());
    }
    if (dx.size() < 3) continue;
    std::nth_element(dx.begin(), dx.begin() + static_cast<long>(dx.size() / 2), dx.end());
    std::nth_element(dy.begin(), dy.begin() + static_cast<long>(dy.size() / 2), dy.end());
    const Eigen::Vector2d offset(dx[dx.size() / 2], dy[dy.size() / 2]);
    for (int j = 0; j < kJointCount; ++j) {
      const auto k = static_cast<std::size_t>(j);
      const Keypoint2& t = s.seen.truth.keypoints[KeypointSequence::at(r, joint_at(j))];
      if (!ok[k] || t.confidence <= 0) continue;
      sum += std::min((px[k] + offset - Eigen::Vector2d(t.x_px, t.y_px)).norm(), 500.0);
      ++n;
    }
  }
  return n ? sum / n : 1e9;
}

void bench_camera() {
  int wins[3] = {0, 0, 0};
  double totals[3] = {0, 0, 0}, seconds[3] = {0, 0, 0};
  const char* names[3] = {"MCMC", "solvePnPRansac", "EPnP"};
  constexpr int kTrials = 10;
  for (int trial = 0; trial < kTrials; ++trial) {
    sim::SessionOptions so;
    so.pairing = sim::Pairing::kInterSubject;
    so.mocap.duration_s = 60;
    so.seed = so.mocap.seed = 100 + static_cast<std::uint32_t>(trial);
    so.camera.azimuth_deg = -40 + 10 * trial;
    const sim::Session s = *sim::synthesize_session(so);
    std::vector<Correspondence> corr;
    std::vector<int> rows;
    for (int r = 0; r < static_cast<int>(s.frames.size()); r += std::max<int>(1, static_cast<int>(s.frames.size()) / 60)) {
      rows.push_back(r);
      std::array<Eigen::Vector3d, kJointCount> joints;
      sim::joints_at(s.mocap.mocap, s.true_mocap_time_s[static_cast<std::size_t>(r)], &joints);
      for (int j = 0; j < kJointCount; ++j) {
        const Keypoint2& d = s.seen.detected.keypoints[KeypointSequence::at(r, joint_at(j))];
        if (d.confidence > 0.3) corr.push_back({joints[static_cast<std::size_t>(j)], {d.x_px, d.y_px}, 1.0});
      }
    }
    const Intrinsics& in = s.rig.nominal.intrinsics;
    double err[3];
    auto t0 = Clock::now();
    Result<CameraPoseEstimate> mcmc = estimate_camera_mcmc(corr, in, poses_around(corr, {2.5, 4.0, 6.0, 9.0}, 8, 1.2));
    seconds[0] += seconds_since(t0);
    err[0] = mcmc ? corrected_error(s, mcmc->camera, rows) : 1e9;
    t0 = Clock::now();
    Result<CameraCalibration> ransac = estimate_camera_pnp(corr, in, PnpMethod::kRansac);
    seconds[1] += seconds_since(t0);
    err[1] = ransac ? corrected_error(s, *ransac, rows) : 1e9;
    t0 = Clock::now();
    Result<CameraCalibration> epnp = estimate_camera_pnp(corr, in, PnpMethod::kEpnp);
    seconds[2] += seconds_since(t0);
    err[2] = epnp ? corrected_error(s, *epnp, rows) : 1e9;
    const double oracle = corrected_error(s, s.rig.nominal, rows);
    for (int k = 0; k < 3; ++k) {
      totals[k] += std::min(err[k], 500.0);
      wins[k] += err[k] < oracle * 1.25;  // within 25% of what the true camera gives
    }
    std::printf("camera trial %d (azimuth %+.0f deg): true camera %.1f px; MCMC %.1f, RANSAC %.1f, EPnP %.1f px\n", trial,
                so.camera.azimuth_deg, oracle, err[0], err[1], err[2]);
  }
  for (int k = 0; k < 3; ++k)
    std::printf("camera %s: %d/%d within 25%% of the true camera's error, mean %.1f px, %.3f s per pose\n", names[k], wins[k], kTrials,
                totals[k] / kTrials, seconds[k] / kTrials);
}

int main(int argc, char** argv) {
  const std::string what = argc > 1 ? argv[1] : "all";
  if (what == "pipeline" || what == "all") bench_pipeline(std::vector<std::string>(argv + std::min(argc, 2), argv + argc));
  if (what == "dtw" || what == "all") bench_dtw();
  if (what == "clean" || what == "all") bench_clean();
  if (what == "ctw" || what == "all") bench_ctw();
  if (what == "camera" || what == "all") bench_camera();
  if (what == "led" || what == "all") bench_led();
  if (what == "dtw-file" && argc > 2) bench_dtw_file(argv[2]);
  return 0;
}
