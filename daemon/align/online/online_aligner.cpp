#include "align/online/online_aligner.hpp"

#include <algorithm>
#include <cmath>

#include "align/pipeline/warp_tools.hpp"

namespace mvalign {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// The main person: the one with the largest summed confidence.
const DetectedPerson* main_person(const KeypointFrame& f) {
  const DetectedPerson* best = nullptr;
  float best_sum = 0;
  for (const DetectedPerson& p : f.persons) {
    float sum = 0;
    for (const Keypoint2& k : p.keypoints) sum += std::max(k.confidence, 0.0f);
    if (sum > best_sum) best_sum = sum, best = &p;
  }
  return best;
}

KeypointSequence rows_of(const KeypointSequence& k, int first, int count) {
  KeypointSequence out;
  out.rate_hz = k.rate_hz;
  out.layout = k.layout;
  out.image_width_px = k.image_width_px;
  out.image_height_px = k.image_height_px;
  out.frame_index.assign(k.frame_index.begin() + first, k.frame_index.begin() + first + count);
  out.person_count.assign(k.person_count.begin() + first, k.person_count.begin() + first + count);
  out.keypoints.assign(k.keypoints.begin() + static_cast<std::ptrdiff_t>(first) * kJointCount,
                       k.keypoints.begin() + static_cast<std::ptrdiff_t>(first + count) * kJointCount);
  return out;
}

template <class V>
void erase_front(V& v, std::size_t n) {
  v.erase(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(std::min(n, v.size())));
}

}  // namespace

Status OnlineAlignOptions::check() const {
  MVALIGN_RETURN_IF_ERROR(acquire.check());
  if (!(acquire_s >= 2)) return invalid_argument("online acquire_s must be >= 2 s");
  if (lag_frames < 1 || lag_frames > 100000) return invalid_argument("online lag_frames must be in [1, 100000]");
  if (!(window_s > 1)) return invalid_argument("online window_s must be > 1 s");
  if (step_frames < 1) return invalid_argument("online step_frames must be >= 1");
  if (!(band_s > 0 && camera_every_s > 0 && camera_history_s > 0)) return invalid_argument("online band_s, camera_every_s, camera_history_s must be > 0");
  if (!(relocalise_ratio > 1)) return invalid_argument("online relocalise_ratio must be > 1");
  if (!(mocap_keep_s >= 2 * window_s)) return invalid_argument("online mocap_keep_s must be at least twice window_s");
  if (!(video_rate_hz > 0 && video_rate_hz <= 1000)) return invalid_argument("online video_rate_hz must be in (0, 1000]");
  if (intrinsics.width_px <= 0 || intrinsics.height_px <= 0) return invalid_argument("online intrinsics need the image size");
  if (lag_frames * 2 > static_cast<int>(window_s * video_rate_hz)) return invalid_argument("online window_s must span at least twice lag_frames");
  return Status::ok();
}

OnlineAligner::OnlineAligner(const OnlineAlignOptions& options) : options_(options) {}

void OnlineAligner::reset() {
  if (!fixed_reference_) mocap_ = MocapSequence{};
  video_ = KeypointSequence{};
  cleaned_ = CleanedKeypoints{};
  warp_s_.clear();
  first_index_ = committed_until_ = last_step_ = last_camera_ = cleaned_first_ = covered_until_ = 0;
  camera_.reset();
  camera_level_px_ = 0;
  high_residuals_ = 0;
  recent_residual_px_.clear();
  acquired_level_px_ = 0;
  lost_since_.reset();
  confidence_ = 0;
  state_ = OnlineState::kAcquiring;
}

void OnlineAligner::set_reference(MocapSequence reference) {
  mocap_ = std::move(reference);
  fixed_reference_ = true;
  reset();
}

void OnlineAligner::feed_mocap(const MocapFrame& frame) {
  if (fixed_reference_ || !(frame.rate_hz > 0)) return;
  if (mocap_.frame_count == 0 || std::abs(frame.rate_hz - mocap_.rate_hz) > 1e-6) {
    mocap_ = MocapSequence{};
    mocap_.rate_hz = frame.rate_hz;
    mocap_.source.format = "stream";
    mocap_first_number_ = frame.frame_number;
    mocap_.start_time_s = frame.frame_number / frame.rate_hz;
  }
  std::int64_t f = frame.frame_number - mocap_first_number_;
  if (f < 0) return;  // older than what we keep
  if (f - mocap_.frame_count > static_cast<std::int64_t>(10 * mocap_.rate_hz)) {  // a long silence: start again
    mocap_first_number_ = frame.frame_number;
    mocap_.start_time_s = frame.frame_number / frame.rate_hz;
    mocap_.resize(0);
    f = 0;
  }
  if (f >= mocap_.frame_count) {  // grow, keeping what is there (MocapSequence::resize clears)
    mocap_.frame_count = static_cast<int>(f) + 1;
    mocap_.joint_in_world_m.resize(static_cast<std::size_t>(mocap_.frame_count) * kJointCount, Eigen::Vector3d::Zero());
    mocap_.valid.resize(static_cast<std::size_t>(mocap_.frame_count) * kJointCount, 0);
  }
  const int at = static_cast<int>(f);
  for (int j = 0; j < kJointCount; ++j) {
    const Joint joint = joint_at(j);
    if (frame.occluded[static_cast<std::size_t>(j)]) continue;
    mocap_.joint_in_world_m[MocapSequence::at(at, joint)] = frame.joint_in_world_m[static_cast<std::size_t>(j)].cast<double>();
    mocap_.valid[MocapSequence::at(at, joint)] = 1;
    // Fill a short gap behind (dropped frames) so that interpolation works across it.
    int last = at - 1;
    while (last >= 0 && at - last <= 10 && !mocap_.has(last, joint)) --last;
    if (last >= 0 && at - last > 1 && at - last <= 10 && mocap_.has(last, joint))
      for (int k = last + 1; k < at; ++k) {
        const double a = static_cast<double>(k - last) / (at - last);
        mocap_.joint_in_world_m[MocapSequence::at(k, joint)] = (1 - a) * mocap_.pos(last, joint) + a * mocap_.pos(at, joint);
        mocap_.valid[MocapSequence::at(k, joint)] = 1;
      }
  }
  // Bounded memory: drop the oldest 10 s once we hold more than mocap_keep_s + 10 s.
  const int keep = static_cast<int>(options_.mocap_keep_s * mocap_.rate_hz), chunk = static_cast<int>(10 * mocap_.rate_hz);
  if (mocap_.frame_count > keep + chunk) {
    erase_front(mocap_.joint_in_world_m, static_cast<std::size_t>(chunk) * kJointCount);
    erase_front(mocap_.valid, static_cast<std::size_t>(chunk) * kJointCount);
    mocap_.frame_count -= chunk;
    mocap_first_number_ += chunk;
    mocap_.start_time_s += chunk / mocap_.rate_hz;
  }
}

std::vector<AlignmentResult> OnlineAligner::feed_keypoints(const KeypointFrame& frame) {
  const std::int64_t index = frame.video_frame_index;
  if (video_.frame_count() == 0) {
    first_index_ = committed_until_ = last_step_ = last_camera_ = covered_until_ = index;
    video_.rate_hz = options_.video_rate_hz;
    video_.layout = "canonical";
    video_.image_width_px = options_.intrinsics.width_px;
    video_.image_height_px = options_.intrinsics.height_px;
  }
  if (index < committed_until_) return {};  // late: already committed
  int row = row_of(index);
  if (row >= video_.frame_count() + options_.max_video_gap_frames) {  // a long gap: start again
    reset();
    return feed_keypoints(frame);
  }
  while (video_.frame_count() <= row) {
    video_.frame_index.push_back(first_index_ + video_.frame_count());
    video_.person_count.push_back(0);
    video_.keypoints.resize(video_.keypoints.size() + kJointCount);
    warp_s_.push_back(kNaN);
  }
  if (const DetectedPerson* p = main_person(frame)) {
    for (int j = 0; j < kJointCount; ++j) video_.keypoints[KeypointSequence::at(row, joint_at(j))] = p->keypoints[static_cast<std::size_t>(j)];
    video_.person_count[static_cast<std::size_t>(row)] = static_cast<std::uint8_t>(std::min<std::size_t>(frame.persons.size(), 255));
  }
  const std::int64_t newest = first_index_ + video_.frame_count() - 1;
  if (state_ == OnlineState::kAcquiring) {
    if (!acquire(false)) return {};
    last_step_ = last_camera_ = newest;
  } else {
    if (lost_since_ && newest - *lost_since_ >= static_cast<std::int64_t>(options_.reacquire_s * options_.video_rate_hz)) {
      reacquire(newest);
      last_step_ = newest;
    }
    if (!options_.external_windows && newest - last_step_ >= options_.step_frames) track(newest);
    if (newest - last_camera_ >= static_cast<std::int64_t>(options_.camera_every_s * options_.video_rate_hz)) {
      refresh_camera();
      last_camera_ = newest;
    }
  }
  return commit_ready();
}

std::vector<AlignmentResult> OnlineAligner::commit_ready() {
  const std::int64_t newest = newest_frame();
  std::int64_t last = newest - options_.lag_frames;
  // Window steps on another thread: wait for them to cover a frame, up to twice the lag.
  if (options_.external_windows) last = std::min(last, std::max(covered_until_, newest - 2 * options_.lag_frames));
  return commit_until(last);
}

bool OnlineAligner::acquire(bool force) {
  const int rows = video_.frame_count();
  if (!force) {
    if (rows < options_.acquire_s * options_.video_rate_hz || mocap_.frame_count < 0.5 * options_.acquire_s * mocap_.rate_hz) return false;
    // Retry every `acquire_retry_s` of video, not every frame.
    const int retry = std::max(1, static_cast<int>(options_.acquire_retry_s * options_.video_rate_hz));
    if ((rows - static_cast<int>(options_.acquire_s * options_.video_rate_hz)) % retry != 0) return false;
  }
  AlignInput in{&mocap_, &video_, options_.video_rate_hz, options_.intrinsics, camera_ ? std::optional(camera_->camera.cam_from_world) : std::nullopt};
  Result<AlignmentRecord> rec = align_offline(in, options_.acquire);
  if (!rec) return false;
  const bool patient = rows < 3 * options_.acquire_s * options_.video_rate_hz;
  if (!force && rec->global.confidence < options_.min_confidence && patient && rec->start.rfind("head-height", 0) == 0) return false;
  confidence_ = rec->global.confidence;
  camera_ = rec->camera;
  options_.intrinsics = rec->camera.camera.intrinsics;  // with the focal length if it was estimated
  camera_level_px_ = rec->camera.mean_distance_px;
  for (int r = committed_until_ - first_index_ > 0 ? row_of(committed_until_) : 0; r < rows; ++r)
    warp_s_[static_cast<std::size_t>(r)] = rec->frames[static_cast<std::size_t>(r)].mocap_time_s;
  cleaned_ = std::move(rec->cleaned);
  cleaned_first_ = first_index_;
  covered_until_ = first_index_ + rows - 1;
  state_ = OnlineState::kTracking;
  return true;
}

void OnlineAligner::track(std::int64_t newest) {
  if (std::optional<WindowJob> job = prepare_window(newest)) apply_window(solve_window(*job));
}

std::optional<WindowJob> OnlineAligner::prepare_window(std::int64_t newest) {
  last_step_ = newest;
  if (!camera_ || state_ == OnlineState::kAcquiring) return std::nullopt;
  const CameraCalibration& cam = camera_->camera;
  const double rate = options_.video_rate_hz, per_video = mocap_.rate_hz / rate;
  const int window = static_cast<int>(options_.window_s * rate);
  // Anchor: a frame whose warp is final (the last committed) or known (acquisition).
  std::int64_t anchor = std::max(first_index_, newest - window + 1);
  if (committed_until_ > first_index_) anchor = std::min(anchor, committed_until_ - 1);
  while (anchor < newest && !std::isfinite(warp_s_[static_cast<std::size_t>(row_of(anchor))])) ++anchor;
  const int a = row_of(anchor), n = static_cast<int>(newest - anchor + 1);
  if (n < 10) return std::nullopt;
  WindowJob job;
  job.anchor = anchor;
  job.per_video = per_video;
  job.f0 = mocap_frame_of(warp_s_[static_cast<std::size_t>(a)]);
  job.mocap_start_s = mocap_.start_time_s;
  job.mocap_rate_hz = mocap_.rate_hz;
  // Predicted warp: known rows as they are, then on at the recent slope.
  job.predicted.assign(static_cast<std::size_t>(n), 0.0);
  double slope = 1.0, last_known = 0;
  int known = 0;
  for (int i = 0; i < n; ++i) {
    const double w = warp_s_[static_cast<std::size_t>(a + i)];
    if (std::isfinite(w)) {
      job.predicted[static_cast<std::size_t>(i)] = (mocap_frame_of(w) - job.f0) / per_video;
      known = i;
      last_known = job.predicted[static_cast<std::size_t>(i)];
    }
  }
  if (known >= 30) slope = std::clamp((last_known - job.predicted[static_cast<std::size_t>(known - 30)]) / 30.0, 0.5, 2.0);
  for (int i = known + 1; i < n; ++i) job.predicted[static_cast<std::size_t>(i)] = last_known + slope * (i - known);
  const int band = std::max(2, static_cast<int>(options_.band_s * rate));
  int m = static_cast<int>(std::ceil(job.predicted.back())) + band + 1;
  m = std::min(m, static_cast<int>(std::floor((mocap_.frame_count - 1 - job.f0) / per_video)) + 1);
  if (m < n / 2 || m < 10) return std::nullopt;  // the mocap is not there yet
  // The mocap projected along the window, and at the predicted warp (for undetected joints).
  const Eigen::Vector2d centre(options_.intrinsics.cx_px, options_.intrinsics.cy_px);
  job.Y.resize(m, 2 * kJointCount);
  for (int y = 0; y < m; ++y) {
    const Projected p = project_at(mocap_, cam, job.f0 + y * per_video);
    for (int j = 0; j < kJointCount; ++j) job.Y.row(y).segment<2>(2 * j) = p.ok[static_cast<std::size_t>(j)] ? p.px[static_cast<std::size_t>(j)] : centre;
  }
  job.fallback.resize(n, 2 * kJointCount);
  for (int i = 0; i < n; ++i) {
    const Projected p = project_at(mocap_, cam, job.f0 + job.predicted[static_cast<std::size_t>(i)] * per_video);
    for (int j = 0; j < kJointCount; ++j) {
      const Eigen::Vector2d v = p.px[static_cast<std::size_t>(j)];
      job.fallback.row(i).segment<2>(2 * j) = v.allFinite() ? v : centre;
    }
  }
  job.rows = rows_of(video_, a, n);
  job.clean = options_.acquire.clean;
  job.ctw = options_.acquire.ctw;
  job.ctw.ends = {false, true};  // anchored where the warp is final, open at the newest frame
  job.ctw.band_radius = band;
  job.ctw.max_iterations = options_.window_ctw_iterations;  // it starts from the last warp: a few alternations settle it
  job.smoothing_frames = options_.acquire.warp_smoothing_frames;
  return job;
}

WindowSolution OnlineAligner::solve_window(const WindowJob& job) {
  WindowSolution out;
  out.anchor = job.anchor;
  const int n = job.rows.frame_count(), m = static_cast<int>(job.Y.rows());
  Result<CleanedKeypoints> cleaned = clean_keypoints(job.rows, job.clean);
  if (!cleaned) return out;
  RowMatrixXd X(n, 2 * kJointCount);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < kJointCount; ++j) {
      const Keypoint2& k = cleaned->keypoints.keypoints[KeypointSequence::at(i, joint_at(j))];
      X.row(i).segment<2>(2 * j) = k.confidence > 0 ? Eigen::Vector2d(k.x_px, k.y_px) : Eigen::Vector2d(job.fallback.row(i).segment<2>(2 * j));
    }
  std::vector<double> clipped = job.predicted;
  for (double& w : clipped) w = std::clamp(w, 0.0, m - 1.0);
  const WarpPath initial = path_from_warp(clipped, m);
  Result<CtwResult> w = ctw(X, job.Y, job.ctw, &initial);
  if (!w) return out;
  const std::vector<double> rows = smooth_warp(warp_centre(w->path, n), job.smoothing_frames);
  for (double r : rows) out.mocap_time_s.push_back(job.mocap_start_s + (job.f0 + r * job.per_video) / job.mocap_rate_hz);
  out.cleaned = std::move(*cleaned);
  out.ok = true;
  return out;
}

void OnlineAligner::apply_window(const WindowSolution& w) {
  if (!w.ok || w.anchor < first_index_ || state_ != OnlineState::kTracking) return;  // stale (reset, trimmed away)
  double floor_s = committed_until_ > first_index_ ? warp_s_[static_cast<std::size_t>(row_of(committed_until_ - 1))] : -1e300;
  for (std::size_t i = 0; i < w.mocap_time_s.size(); ++i) {
    const std::int64_t index = w.anchor + static_cast<std::int64_t>(i);
    if (index < committed_until_) continue;  // final
    if (row_of(index) >= video_.frame_count()) break;
    floor_s = std::max(floor_s, w.mocap_time_s[i]);
    warp_s_[static_cast<std::size_t>(row_of(index))] = floor_s;
  }
  cleaned_ = w.cleaned;
  cleaned_first_ = w.anchor;
  covered_until_ = std::max(covered_until_, w.anchor + static_cast<std::int64_t>(w.mocap_time_s.size()) - 1);
}

bool OnlineAligner::wants_window() const {
  const std::int64_t newest = first_index_ + video_.frame_count() - 1;
  return state_ == OnlineState::kTracking && newest - last_step_ >= options_.step_frames;
}

void OnlineAligner::refresh_camera() {
  if (!camera_) return;
  const double rate = options_.video_rate_hz;
  const std::int64_t from = std::max(first_index_, committed_until_ - static_cast<std::int64_t>(options_.camera_history_s * rate));
  const std::int64_t count = committed_until_ - from;
  if (count < 30) return;
  const std::int64_t step = std::max<std::int64_t>(1, count / options_.acquire.camera_frames);
  std::vector<Correspondence> corr;
  for (std::int64_t index = from; index < committed_until_; index += step) {
    const int r = row_of(index);
    std::array<Eigen::Vector3d, kJointCount> joints;
    std::array<bool, kJointCount> valid;
    mocap_joints_at(mocap_, mocap_frame_of(warp_s_[static_cast<std::size_t>(r)]), &joints, &valid);
    for (int j = 0; j < kJointCount; ++j) {
      const Keypoint2& k = video_.keypoints[KeypointSequence::at(r, joint_at(j))];
      if (valid[static_cast<std::size_t>(j)] && k.confidence >= options_.acquire.min_detection_confidence)
        corr.push_back({joints[static_cast<std::size_t>(j)], {k.x_px, k.y_px}, 1.0});
    }
  }
  if (corr.size() < 12) return;
  const McmcCameraOptions& base = options_.acquire.camera;
  const double current = mean_clamped_distance(camera_->camera, corr, base.clamp_px);
  if (current > options_.relocalise_ratio * std::max(camera_level_px_, 2.0)) {
    if (++high_residuals_ >= 2) {  // the camera moved: search again from scratch
      state_ = OnlineState::kRelocalising;
      std::vector<Rigid3> starts = poses_around(corr, {2.5, 4.0, 6.0, 9.0}, 8, 1.2);
      starts.insert(starts.begin(), camera_->camera.cam_from_world);
      Result<CameraPoseEstimate> est = estimate_camera_mcmc(corr, options_.intrinsics, starts, base);
      if (est) {
        camera_ = *est;
        camera_level_px_ = est->mean_distance_px;
        ++relocalisations_;
      }
      high_residuals_ = 0;
      state_ = OnlineState::kTracking;
    }
    return;
  }
  high_residuals_ = 0;
  Result<CameraPoseEstimate> est = estimate_camera_mcmc(corr, options_.intrinsics, {camera_->camera.cam_from_world}, warm_start(base, 1));
  if (est && est->mean_distance_px < current) camera_ = *est;
  camera_level_px_ = 0.8 * camera_level_px_ + 0.2 * std::min(current, est ? est->mean_distance_px : current);
}

AlignmentResult OnlineAligner::result_for(int row) const {
  AlignmentResult r;
  r.video_frame_index = first_index_ + row;
  r.mocap_time_s = warp_s_[static_cast<std::size_t>(row)];
  r.state = ResultState::kCommitted;
  r.camera = {camera_->camera, camera_->rotation_sd_deg, camera_->position_sd_m, options_.acquire.camera.estimate_focal};
  const Projected p = project_at(mocap_, camera_->camera, mocap_frame_of(r.mocap_time_s));
  const std::int64_t crow = r.video_frame_index - cleaned_first_;
  const bool have_clean = crow >= 0 && crow < cleaned_.keypoints.frame_count();
  std::vector<double> dx, dy;
  std::array<Keypoint2, kJointCount> det{};
  for (int j = 0; j < kJointCount; ++j) {
    const auto k = static_cast<std::size_t>(j);
    det[k] = have_clean ? cleaned_.keypoints.keypoints[KeypointSequence::at(static_cast<int>(crow), joint_at(j))]
                        : video_.keypoints[KeypointSequence::at(row, joint_at(j))];
    r.joints[k].flags = have_clean ? cleaned_.flags[static_cast<std::size_t>(crow) * kJointCount + k] : (det[k].confidence > 0 ? kMeasured : 0);
    if (p.ok[k] && det[k].confidence >= options_.acquire.min_detection_confidence) {
      dx.push_back(det[k].x_px - p.px[k].x());
      dy.push_back(det[k].y_px - p.px[k].y());
    }
  }
  const Eigen::Vector2d offset = dx.size() >= 3 ? Eigen::Vector2d(median_of(dx), median_of(dy)) : Eigen::Vector2d::Zero();
  r.offset_px = offset.cast<float>();
  double sum = 0;
  int n = 0;
  for (int j = 0; j < kJointCount; ++j) {
    const auto k = static_cast<std::size_t>(j);
    JointAlignment& ja = r.joints[k];
    ja.projected_px = p.ok[k] ? Eigen::Vector2d(p.px[k] + offset).cast<float>() : Eigen::Vector2f(NAN, NAN);
    ja.detected_px = {det[k].x_px, det[k].y_px};
    ja.confidence = det[k].confidence;
    if (p.ok[k] && det[k].confidence > 0) {
      ja.residual_px = (ja.projected_px - ja.detected_px).norm();
      sum += ja.residual_px;
      ++n;
    }
  }
  r.mean_residual_px = n ? static_cast<float>(sum / n) : -1.0f;
  r.temporal_confidence = static_cast<float>(confidence_);
  r.spatial_confidence = n ? static_cast<float>(std::clamp(1.0 - sum / n / 50.0, 0.0, 1.0)) : 0.0f;
  return r;
}

std::vector<AlignmentResult> OnlineAligner::commit_until(std::int64_t last) {
  std::vector<AlignmentResult> out;
  if (state_ == OnlineState::kAcquiring || !camera_) return out;
  const std::int64_t newest = first_index_ + video_.frame_count() - 1;
  last = std::min(last, newest);
  for (; committed_until_ <= last; ++committed_until_) {
    const int r = row_of(committed_until_);
    double& w = warp_s_[static_cast<std::size_t>(r)];
    if (!std::isfinite(w)) w = r > 0 && std::isfinite(warp_s_[static_cast<std::size_t>(r - 1)])
                                   ? warp_s_[static_cast<std::size_t>(r - 1)] + 1.0 / options_.video_rate_hz
                                   : mocap_.start_time_s;
    if (r > 0 && std::isfinite(warp_s_[static_cast<std::size_t>(r - 1)])) w = std::max(w, warp_s_[static_cast<std::size_t>(r - 1)]);
    out.push_back(result_for(r));
    watch_residual(out.back().mean_residual_px, newest);
  }
  trim();
  return out;
}

void OnlineAligner::watch_residual(double residual_px, std::int64_t newest) {
  if (!(residual_px >= 0)) return;
  recent_residual_px_.push_back(residual_px);
  const std::size_t window = static_cast<std::size_t>(5 * options_.video_rate_hz);
  if (recent_residual_px_.size() > window) recent_residual_px_.pop_front();
  if (recent_residual_px_.size() < window) return;
  const double level = median_of(std::vector<double>(recent_residual_px_.begin(), recent_residual_px_.end()));
  if (acquired_level_px_ <= 0) {
    acquired_level_px_ = level;
    return;
  }
  // A warp that lost its way (a repeated movement taken for the next one, a cut in the video)
  // does not come back by itself: the residuals say so, and the video since then is aligned
  // afresh once there is enough of it (feed_keypoints).
  if (!lost_since_ && level > std::max(options_.lost_ratio * acquired_level_px_, options_.lost_floor_px))
    lost_since_ = newest - options_.lag_frames - static_cast<std::int64_t>(recent_residual_px_.size() / 2);  // where the median crossed
}

bool OnlineAligner::reacquire(std::int64_t newest) {
  const int rows = static_cast<int>(newest - std::max(first_index_, *lost_since_) + 1);
  lost_since_.reset();
  recent_residual_px_.clear();
  acquired_level_px_ = 0;
  const int first = row_of(newest) - rows + 1;
  const KeypointSequence recent = rows_of(video_, first, rows);
  AlignInput in{&mocap_, &recent, options_.video_rate_hz, options_.intrinsics, std::optional(camera_->camera.cam_from_world)};
  Result<AlignmentRecord> rec = align_offline(in, options_.acquire);
  if (!rec) return false;
  ++reacquisitions_;
  camera_ = rec->camera;
  camera_level_px_ = rec->camera.mean_distance_px;
  for (int i = 0; i < rows; ++i)
    if (first_index_ + first + i >= committed_until_) warp_s_[static_cast<std::size_t>(first + i)] = rec->frames[static_cast<std::size_t>(i)].mocap_time_s;
  cleaned_ = std::move(rec->cleaned);
  cleaned_first_ = first_index_ + first;
  covered_until_ = std::max(covered_until_, newest);
  return true;
}

std::vector<AlignmentResult> OnlineAligner::flush() {
  if (video_.frame_count() == 0) return {};
  const std::int64_t newest = newest_frame();
  if (state_ == OnlineState::kAcquiring) {
    // The input ended before acquisition: align whatever arrived (two seconds at least).
    if (video_.frame_count() < 2 * options_.video_rate_hz || !acquire(true)) return {};
  } else {
    track(newest);
  }
  return commit_until(newest);
}

void OnlineAligner::trim() {
  // Keep the rows a window needs behind the committed frame; drop older ones in chunks.
  const std::int64_t keep_from = committed_until_ - static_cast<std::int64_t>(options_.window_s * options_.video_rate_hz) -
                                 static_cast<std::int64_t>(options_.camera_history_s * options_.video_rate_hz);
  const std::int64_t excess = keep_from - first_index_;
  if (excess < 300) return;
  const auto n = static_cast<std::size_t>(excess);
  erase_front(video_.frame_index, n);
  erase_front(video_.person_count, n);
  erase_front(video_.keypoints, n * kJointCount);
  for (std::size_t i = 0; i < n; ++i) warp_s_.pop_front();
  first_index_ += excess;
}

}  // namespace mvalign
