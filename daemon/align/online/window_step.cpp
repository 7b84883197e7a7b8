// The sliding-window CTW step of the online aligner: when it is due, what it holds, how it is solved.
#include <algorithm>
#include <cmath>

#include "align/online/keypoint_rows.hpp"
#include "align/online/online_aligner.hpp"
#include "align/pipeline/frame_joints.hpp"
#include "align/pipeline/limb_labels.hpp"
#include "align/pipeline/subframe_shift.hpp"
#include "align/pipeline/warp_tools.hpp"

namespace mvalign {

namespace {

// The mocap projected along the window (m Y rows from job->f0), and at the predicted warp (for
// undetected joints); the image centre where a joint does not project.
void project_window(WindowJob* job, const MocapSequence& mocap, const CameraCalibration& cam, const Eigen::Vector2d& centre, int m, int arrived) {
  const auto n = static_cast<int>(job->predicted.size());
  job->Y.resize(m, 2 * kJointCount);
  job->y_ok.assign(static_cast<std::size_t>(m) * kJointCount, 0);
  for (int y = 0; y < m; ++y) {
    const Projected p = project_at(mocap, cam, job->f0 + y * job->per_video, arrived);
    for (int j = 0; j < kJointCount; ++j) {
      const auto k = static_cast<std::size_t>(j);
      job->Y.row(y).segment<2>(2 * j) = p.ok[k] ? p.px[k] : centre;
      job->y_ok[static_cast<std::size_t>(y) * kJointCount + k] = p.ok[k];
    }
  }
  job->fallback.resize(n, 2 * kJointCount);
  for (int i = 0; i < n; ++i) {
    const Projected p = project_at(mocap, cam, job->f0 + job->predicted[static_cast<std::size_t>(i)] * job->per_video, arrived);
    for (int j = 0; j < kJointCount; ++j) {
      const Eigen::Vector2d v = p.px[static_cast<std::size_t>(j)];
      job->fallback.row(i).segment<2>(2 * j) = v.allFinite() ? v : centre;
    }
  }
}

// How the job is solved: CTW anchored where the warp is final and open at the newest frame,
// its smoothing and its sub-frame refinement.
void set_solve_options(WindowJob* job, const OnlineAlignOptions& o, int band, bool reference) {
  const double rate = o.video_rate_hz;
  job->ctw = o.acquire.ctw;
  job->ctw.ends = {false, true};
  job->ctw.band_radius = band;
  job->ctw.max_iterations = o.window_ctw_iterations;  // see the option: one, the alternation spans steps
  job->alternative_regularisation = reference ? o.window_alternative_regularisation : 0;
  job->alternative_ratio = o.acquire.ctw_alternative_ratio;
  job->smoothing_frames = static_cast<int>(std::lround(o.window_smoothing_s * rate));
  job->cliff_rows = o.acquire.warp_cliff_s * rate;
  job->refine_rows = static_cast<int>(o.refine_s * rate);
  job->refine_shift_frames = o.acquire.refine_shift_frames;
  job->min_detection_confidence = o.acquire.min_detection_confidence;
  job->clamp_px = o.acquire.camera.clamp_px;
  job->limb_swap_ratio = o.limb_swap_ratio;
  job->open_end_tempo_ratio = o.open_end_tempo_ratio;
  job->open_end_apart_rows = o.open_end_apart_s * rate;
}

}  // namespace

std::optional<WindowJob> OnlineAligner::prepare_window() {
  if (windows_.out() || !camera_.camera() || state_ == OnlineState::kAcquiring) return std::nullopt;
  if (newest_frame() < next_step() || window_blocked()) return std::nullopt;
  camera_.take_effect_before(next_step());
  const std::int64_t end = windows_.hand_out();
  std::optional<WindowJob> job = window_job(end);
  if (!job) {  // nothing to solve (the mocap is not there yet, too few rows): its frames still go out
    job = WindowJob{};
    job->end = end;
  }
  job->epoch = epoch_;
  return job;
}

// The performer's recent tempo [mocap s per video s], over the window of n frames from anchor:
// the line's rate when locked, else the slope of the last committed stretch (the open end of the
// last window bends: its mocap stops there). The window's mocap is sampled at it, so that the
// DTW's diagonal is that tempo and its step penalty holds the warp to it, not to the video's rate
// (another performer's faster or slower routine; a penalty toward the video's rate made the open
// end lag).
double OnlineAligner::window_tempo(std::int64_t anchor, int n) const {
  const double rate = options_.video_rate_hz;
  const std::int64_t committed = ledger_.committed_until();
  double tempo = 1;
  const auto tempo_frames = static_cast<std::int64_t>(options_.tempo_s * rate);
  const std::int64_t slope_to = committed - 1, slope_from = std::max(ledger_.current_from(), slope_to - tempo_frames);
  if (lock_.locked()) {
    tempo = lock_.rate();
  } else if (slope_to - slope_from >= std::min<std::int64_t>(30, tempo_frames)) {
    const double rise_s = ledger_.warp_s(slope_to) - ledger_.warp_s(slope_from);
    if (std::isfinite(rise_s)) tempo = std::clamp(rise_s * rate / static_cast<double>(slope_to - slope_from), 0.5, 2.0);
  } else {  // just acquired: the acquisition's warp
    int last = -1;
    for (int i = 0; i < n; ++i) if (std::isfinite(ledger_.warp_s(anchor + i))) last = i;
    if (last >= 30) tempo = std::clamp((ledger_.warp_s(anchor + last) - ledger_.warp_s(anchor + last - 30)) * rate / 30.0, 0.5, 2.0);
  }
  return tempo;
}

std::optional<WindowJob> OnlineAligner::window_job(std::int64_t end) {
  const CameraCalibration& cam = camera_.camera()->camera;
  const double rate = options_.video_rate_hz;
  const int window = static_cast<int>(options_.window_s * rate);
  // Anchor: a frame whose warp is final (the last committed) or known (acquisition).
  const std::int64_t committed = ledger_.committed_until();
  std::int64_t anchor = std::max(ledger_.first(), end - window + 1);
  if (committed > ledger_.first()) anchor = std::min(anchor, committed - 1);
  anchor = std::max(anchor, ledger_.warp_from());
  while (anchor < end && !std::isfinite(ledger_.warp_s(anchor))) ++anchor;
  const int a = row_of(anchor);
  int n = static_cast<int>(end - anchor + 1);
  if (n < 10) return std::nullopt;
  const double per_video = mocap().rate_hz / rate * window_tempo(anchor, n);  // mocap frames per Y row
  WindowJob job;
  job.anchor = anchor;
  job.end = end;
  job.per_video = per_video;
  job.f0 = mocap_frame_of(ledger_.warp_s(anchor));
  job.mocap_start_s = mocap().start_time_s;
  job.mocap_rate_hz = mocap().rate_hz;
  // Predicted warp [Y rows]: known rows as they are, then on the line or at the tempo (one Y row a row).
  job.predicted.assign(static_cast<std::size_t>(n), 0.0);
  double last_known = 0;
  int known = 0;
  for (int i = 0; i < n; ++i) {
    const double w = ledger_.warp_s(anchor + i);
    if (std::isfinite(w)) {
      job.predicted[static_cast<std::size_t>(i)] = (mocap_frame_of(w) - job.f0) / per_video;
      known = i;
      last_known = job.predicted[static_cast<std::size_t>(i)];
    }
  }
  for (int i = known + 1; i < n; ++i)
    job.predicted[static_cast<std::size_t>(i)] = lock_.locked() ? (mocap_frame_of(lock_.at(anchor + i)) - job.f0) / per_video
                                                                : last_known + (i - known);
  // With a sync box or frame_sync the warp is known: the window only cleans its detections.
  if (const std::vector<double> given = known_mocap_time_s(anchor, n); !given.empty()) {
    for (int i = 0; i < n; ++i) job.predicted[static_cast<std::size_t>(i)] = (mocap_frame_of(given[static_cast<std::size_t>(i)]) - job.f0) / per_video;
    job.known = true;
  }
  const int band = std::max(2, static_cast<int>(options_.band_s * rate));
  // Only the mocap that had arrived with the step's frame: the same window however late it runs.
  const int arrived = arrived_mocap(end);
  const double arrived_rows = (arrived - 1 - job.f0) / per_video;  // Y rows of it from f0
  // Video that reaches us ahead of its mocap: the window ends at the last row whose predicted
  // mocap has arrived. Its open end would otherwise squeeze the rows beyond onto the mocap's
  // last frame; they are solved by a later step, or committed on the prediction.
  int solvable = n;
  while (solvable > 0 && job.predicted[static_cast<std::size_t>(solvable - 1)] > arrived_rows) --solvable;
  if (solvable < 10) return std::nullopt;  // the mocap is not there yet
  if (solvable < n) {
    n = solvable;
    job.predicted.resize(static_cast<std::size_t>(n));
  }
  int m = static_cast<int>(std::ceil(job.predicted.back())) + band + 1;
  m = std::min(m, static_cast<int>(std::floor(arrived_rows)) + 1);
  if (m < n / 2 || m < 10) return std::nullopt;
  job.rows = rows_of(video_, a, n);
  job.final_rows = static_cast<int>(std::clamp<std::int64_t>(committed - anchor, 0, n));
  job.clean = options_.acquire.clean;
  if (job.known) {  // solve_window only cleans and clamps the warp to the mocap's m rows: nothing to project
    job.Y.resize(m, 0);
    return job;
  }
  project_window(&job, mocap(), cam, Eigen::Vector2d(options_.intrinsics.cx_px, options_.intrinsics.cy_px), m, arrived);
  set_solve_options(&job, options_, band, mocap_.fixed());
  return job;
}

namespace {

// How well window row i fits at Y row y (fractional: projections between Y rows interpolated
// linearly), after the frame's offset. On the detector's own measurements, as offline
// (AlignContext::measured): the cleaner's choices lag fast motion.
double window_frame_cost(const WindowJob& job, const FrameDetections& d, double y) {
  const int m = static_cast<int>(job.Y.rows());
  const int y0 = std::min(static_cast<int>(y), m - 2);
  const double u = y - y0;
  Projected p;
  for (int j = 0; j < kJointCount; ++j) {
    const auto k = static_cast<std::size_t>(j);
    p.px[k] = (1 - u) * job.Y.row(y0).segment<2>(2 * j).transpose() + u * job.Y.row(y0 + 1).segment<2>(2 * j).transpose();
    p.ok[k] = job.y_ok[static_cast<std::size_t>(y0) * kJointCount + k] && job.y_ok[static_cast<std::size_t>(y0 + 1) * kJointCount + k];
  }
  return frame_fit(d, p, job.clamp_px).cost_px;
}
double window_frame_cost(const WindowJob& job, int i, double y) {
  return window_frame_cost(job, usable_detections(job.rows, i, job.min_detection_confidence, nullptr), y);
}

// The sub-frame shift of a window's warp (`rows`: Y row per window row) that fits its last
// refine_rows rows best.
double refine_shift(const WindowJob& job, const std::vector<double>& rows) {
  const int n = static_cast<int>(rows.size()), m = static_cast<int>(job.Y.rows());
  const int first = std::max(0, n - job.refine_rows);
  const int stride = std::max(1, job.refine_rows / 75);  // 75 rows tell a sub-frame shift about as well as all (5 s: 150 at 30 fps, 300 at 60)
  return best_shift([&](double s) {
    double sum = 0;
    for (int i = first; i < n; i += stride) {
      const double y = rows[static_cast<std::size_t>(i)];
      // Only rows that every shift keeps inside the mocap: one outside would cost nothing.
      if (y - job.refine_shift_frames >= 0 && y + job.refine_shift_frames <= m - 1) sum += window_frame_cost(job, i, y + s);
    }
    return sum;
  }, job.refine_shift_frames);
}

// The whole window's fit along a warp [px, summed over every other row or so].
double window_fit(const WindowJob& job, const std::vector<double>& rows) {
  const int n = static_cast<int>(rows.size()), m = static_cast<int>(job.Y.rows());
  const int stride = std::max(1, n / 150);
  double sum = 0;
  for (int i = 0; i < n; i += stride) sum += window_frame_cost(job, i, std::clamp(rows[static_cast<std::size_t>(i)], 0.0, m - 1.0));
  return sum;
}

// The window's rows not yet committed (its open end) on a straight line from the last committed
// row, at the tempo [1 / open_end_tempo_ratio, open_end_tempo_ratio] x the window's (in steps of
// 0.05) whose line they fit best (window_frame_cost: the joints themselves, after the frame's
// offset, clamped), where that fits them better than the CTW warp and departs from it by at least
// open_end_apart_rows somewhere. CTW compares the frames in canonical space, where a detector's
// errors (a leg labelled as the other, a second of jitter) flatten the valley, and its step
// penalty then holds the tempo the window was sampled at: a tempo that once ran wrong went on,
// 2 x or 0.5 x for seconds (MediaPipe on the rendered 5-minute session); the joints' own fit
// still tells the right moment there. A line near the CTW warp is no such error, and CTW times
// finer than a line: kept.
void straighten_open_end(const WindowJob& job, std::vector<double>* rows) {
  const int n = static_cast<int>(rows->size()), m = static_cast<int>(job.Y.rows()), first = job.final_rows;
  if (first < 1 || first > n - 5) return;  // nothing final to start from, or too little to tell
  std::vector<FrameDetections> detections;  // read once: each of the ~30 lines is costed on them
  for (int i = first; i < n; ++i) detections.push_back(usable_detections(job.rows, i, job.min_detection_confidence, nullptr));
  auto open_end_cost = [&](auto&& y_of) {
    double sum = 0;
    for (int i = first; i < n; ++i)
      sum += window_frame_cost(job, detections[static_cast<std::size_t>(i - first)], std::clamp(y_of(i), 0.0, m - 1.0));
    return sum;
  };
  const double y0 = job.predicted[static_cast<std::size_t>(first - 1)];  // the last committed row's warp
  auto line = [&](double tempo, int i) { return y0 + (i - first + 1) * tempo; };
  double best = open_end_cost([&](int i) { return (*rows)[static_cast<std::size_t>(i)]; }), best_tempo = 0;
  for (double tempo = 1 / job.open_end_tempo_ratio; tempo <= job.open_end_tempo_ratio + 1e-9; tempo += 0.05) {
    double apart = 0;
    for (int i = first; i < n; ++i) apart = std::max(apart, std::abs(line(tempo, i) - (*rows)[static_cast<std::size_t>(i)]));
    if (apart < job.open_end_apart_rows) continue;
    if (const double c = open_end_cost([&](int i) { return line(tempo, i); }); c < best) {
      best = c;
      best_tempo = tempo;
    }
  }
  if (best_tempo > 0)
    for (int i = first; i < n; ++i) (*rows)[static_cast<std::size_t>(i)] = line(best_tempo, i);
}

// The window's CTW warp from `initial`, smoothed [Y row per window row]; empty when it fails.
std::vector<double> window_warp(const WindowJob& job, const RowMatrixXd& X, const WarpPath& initial, const CtwOptions& options) {
  Result<CtwResult> w = ctw(X, job.Y, options, &initial);
  if (!w) return {};
  return smooth_warp(warp_centre(w->path, static_cast<int>(X.rows())), job.smoothing_frames, job.cliff_rows);
}

}  // namespace

WindowSolution OnlineAligner::solve_window(const WindowJob& job) {
  WindowSolution out;
  out.epoch = job.epoch;
  out.anchor = job.anchor;
  out.end = job.end;
  const int n = job.rows.frame_count(), m = static_cast<int>(job.Y.rows());
  if (n == 0 || m == 0) return out;  // a step with nothing to solve
  if (job.limb_swap_ratio > 0 && !job.known) {  // on the worker: the loop only prepares the job
    WindowJob matched = job;
    match_limb_labels(&matched.rows, matched.fallback, {job.min_detection_confidence, job.limb_swap_ratio});
    matched.limb_swap_ratio = 0;
    return solve_window(matched);
  }
  Result<CleanedKeypoints> cleaned = clean_keypoints(job.rows, job.clean);
  if (!cleaned) return out;
  if (job.known) {
    for (double r : job.predicted) out.mocap_time_s.push_back(job.mocap_start_s + (job.f0 + std::clamp(r, 0.0, m - 1.0) * job.per_video) / job.mocap_rate_hz);
    out.cleaned = std::move(*cleaned);
    out.ok = true;
    return out;
  }
  RowMatrixXd X(n, 2 * kJointCount);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < kJointCount; ++j) {
      const Keypoint2& k = cleaned->keypoints.keypoints[KeypointSequence::at(i, joint_at(j))];
      X.row(i).segment<2>(2 * j) = k.confidence > 0 ? Eigen::Vector2d(k.x_px, k.y_px) : Eigen::Vector2d(job.fallback.row(i).segment<2>(2 * j));
    }
  std::vector<double> clipped = job.predicted;
  for (double& w : clipped) w = std::clamp(w, 0.0, m - 1.0);
  const WarpPath initial = path_from_warp(clipped, m);
  std::vector<double> rows = window_warp(job, X, initial, job.ctw);
  if (rows.empty()) return out;
  // As offline (camera_warp_rounds.cpp): a more regularised CCA's warp where it fits clearly better.
  if (job.alternative_regularisation > 0 && job.alternative_regularisation != job.ctw.cca.regularisation) {
    CtwOptions alternative = job.ctw;
    alternative.cca.regularisation = job.alternative_regularisation;
    std::vector<double> other = window_warp(job, X, initial, alternative);
    if (!other.empty() && window_fit(job, other) < job.alternative_ratio * window_fit(job, rows)) rows = std::move(other);
  }
  if (job.open_end_tempo_ratio > 1) straighten_open_end(job, &rows);
  if (job.refine_rows > 0) {
    double shift = refine_shift(job, rows);
    // At the edge of the range the warp is off by more than a frame or so: that is for the DTW
    // of later steps to correct. Taken, it ratchets: the monotone floor keeps the forward shifts
    // and holds the backward ones (another performer's tempo: the warp ran seconds ahead).
    if (std::abs(shift) >= 0.999 * job.refine_shift_frames) shift = 0;
    for (double& r : rows) r += shift;
  }
  for (double r : rows) out.mocap_time_s.push_back(job.mocap_start_s + (job.f0 + r * job.per_video) / job.mocap_rate_hz);
  out.cleaned = std::move(*cleaned);
  out.ok = true;
  return out;
}

}  // namespace mvalign
