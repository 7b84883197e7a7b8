#include "align/online/online_aligner.hpp"

#include <algorithm>
#include <cmath>

#include "align/online/keypoint_rows.hpp"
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

template <class V>
void erase_front(V& v, std::size_t n) {
  v.erase(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(std::min(n, v.size())));
}


// The loss test's view of a frame: the median over joints, not the mean, so that one badly
// detected joint (a detector's outlier the cleaning kept) does not look like a lost warp; a lost
// warp moves every joint.
double median_joint_residual_px(const AlignmentResult& r) {
  std::vector<double> px;
  for (const JointAlignment& j : r.joints)
    if (j.residual_px >= 0) px.push_back(j.residual_px);
  return px.size() >= 3 ? median_of(px) : -1.0;
}

}  // namespace

// Messages name the settings keys (align/options_table.cpp).
Status OnlineAlignOptions::check() const {
  MVALIGN_RETURN_IF_ERROR(acquire.check());
  if (!(acquire_s >= 2 && sync_acquire_s >= 2)) return invalid_argument("alignment.acquire_s and alignment.sync_acquire_s must be >= 2 s");
  if (!std::isfinite(frame_sync_offset_s)) return invalid_argument("alignment.frame_sync_offset_s must be a number");
  if (lag_frames < 1 || lag_frames > 100000) return invalid_argument("alignment.lag_frames must be in [1, 100000]");
  if (!(mocap_wait_s >= 0 && mocap_wait_s <= 600)) return invalid_argument("alignment.mocap_wait_s must be in [0, 600]");
  if (!(window_s > 1)) return invalid_argument("alignment.window_s must be > 1 s");
  if (!(window_alternative_regularisation >= 0 && window_alternative_regularisation < 1))
    return invalid_argument("alignment.window_alternative_regularisation must be in [0, 1)");
  if (step_frames < 1) return invalid_argument("alignment.step_frames must be >= 1");
  if (!(limb_swap_ratio >= 0 && limb_swap_ratio < 1)) return invalid_argument("alignment.limb_swap_ratio must be in [0, 1)");
  if (!(open_end_tempo_ratio >= 0 && open_end_tempo_ratio <= 4 && open_end_apart_s >= 0))
    return invalid_argument("alignment.open_end_tempo_ratio must be in [0, 4] and alignment.open_end_apart_s >= 0");
  if (!(refine_s >= 0)) return invalid_argument("alignment.refine_s must be >= 0");
  if (!(tempo_s > 0 && reacquire_agree_s >= 0 && reacquire_better > 0 && reacquire_better <= 1))
    return invalid_argument("alignment.tempo_s must be > 0, alignment.reacquire_agree_s >= 0, alignment.reacquire_better in (0, 1]");
  if (!(ambiguous_fit_ratio >= 1 && ambiguous_apart_s > 0 && acquire_rival_screen_ratio >= 0 && newest_fit_ratio >= 1))
    return invalid_argument("alignment.ambiguous_fit_ratio must be >= 1, alignment.ambiguous_apart_s > 0, alignment.acquire_rival_screen_ratio >= 0 "
                            "and alignment.newest_fit_ratio >= 1");
  if (!(reacquire_s >= 2 && reacquire_before_s >= 0 && reacquire_reach_s > 0 && reacquire_again_s >= reacquire_s && reacquire_span_s >= 0))
    return invalid_argument("alignment.reacquire_s must be >= 2 s, alignment.reacquire_before_s >= 0, alignment.reacquire_reach_s > 0, "
                            "alignment.reacquire_again_s >= alignment.reacquire_s and alignment.reacquire_span_s >= 0");
  MVALIGN_RETURN_IF_ERROR(lock.check().with_context("alignment.lock"));
  if (!(lock_evidence_back_s >= 0 && lock_evidence_back_s < window_s)) return invalid_argument("alignment.lock_evidence_back_s must be in [0, alignment.window_s)");
  if (!(min_inliers >= 0 && min_inliers <= 1)) return invalid_argument("alignment.min_inliers must be in [0, 1]");
  MVALIGN_RETURN_IF_ERROR(sync.check());
  if (camera_delay_frames < 0) return invalid_argument("alignment.camera_delay_frames must be >= 0");
  if (!(band_s > 0 && camera_every_s > 0 && camera_history_s > 0 && relocalise_history_s > 0))
    return invalid_argument("alignment.band_s, camera_every_s, camera_history_s and relocalise_history_s must be > 0");
  if (!(relocalise_ratio > 1)) return invalid_argument("alignment.relocalise_ratio must be > 1");
  if (!(mocap_keep_s >= 2 * window_s)) return invalid_argument("alignment.mocap_keep_s must be at least twice alignment.window_s");
  if (!(video_rate_hz > 0 && video_rate_hz <= 1000)) return invalid_argument("camera.video_rate_hz must be in (0, 1000]");
  if (intrinsics.width_px <= 0 || intrinsics.height_px <= 0) return invalid_argument("the camera's image size is unknown: give camera.calibration, or camera.width_px and camera.height_px");
  if (!(window_smoothing_s >= 0 && commit_smoothing_s >= 0 && commit_smoothing_s <= 10))
    return invalid_argument("alignment.window_smoothing_s must be >= 0 and alignment.commit_smoothing_s in [0, 10] s");
  if (lag_frames * 2 > static_cast<int>(window_s * video_rate_hz)) return invalid_argument("alignment.window_s must span at least twice alignment.lag_frames");
  if (window_ctw_iterations < 1 || max_video_gap_frames < 1) return invalid_argument("alignment.window_ctw_iterations and alignment.max_video_gap_frames must be >= 1");
  return Status::ok();
}

namespace {
CameraTrackingOptions camera_tracking_options(const OnlineAlignOptions& o) {
  return {o.camera_every_s, o.camera_delay_frames, o.camera_history_s, o.relocalise_history_s, o.relocalise_ratio,
          o.acquire.camera_frames, o.video_rate_hz, o.acquire.camera, o.acquire.camera_starts};
}

LinearWarpLockOptions lock_options(const OnlineAlignOptions& o) {
  LinearWarpLockOptions l = o.lock;
  l.video_rate_hz = o.video_rate_hz;
  return l;
}
}  // namespace

OnlineAligner::OnlineAligner(const OnlineAlignOptions& options)
    : options_(options),
      mocap_(options.mocap_keep_s),
      windows_(options.step_frames),
      camera_(camera_tracking_options(options)),
      loss_({options.lost_ratio, options.lost_floor_px, options.video_rate_hz}),
      ledger_({options.lag_frames, options.commit_smoothing_s, options.acquire.warp_cliff_s, options.video_rate_hz}),
      sync_(options.sync),
      lock_(lock_options(options)) {}

void OnlineAligner::feed_sync(const SyncEvent& event) { sync_.feed(event); }

std::vector<double> OnlineAligner::known_mocap_time_s(std::int64_t first, int count) const {
  std::vector<double> out;
  if (frame_synced()) {
    const double t0_s = mocap().start_time_s + options_.frame_sync_offset_s;
    for (int i = 0; i < count; ++i) out.push_back(t0_s + static_cast<double>(first + i) / options_.video_rate_hz);
  } else if (synced() && mocap().rate_hz > 0) {
    for (int i = 0; i < count; ++i) out.push_back(*sync_.mocap_frame_of(first + i) / mocap().rate_hz);
  }
  return out;
}

std::int64_t OnlineAligner::frames_outside_reference() const {
  if (!frame_synced() || video_.frame_count() == 0 || mocap().frame_count == 0) return 0;
  const double rate = options_.video_rate_hz, offset_s = options_.frame_sync_offset_s;
  const double span_s = (mocap().frame_count - 1) / mocap().rate_hz;
  // Frame i is inside when 0 <= offset_s + i / rate <= span_s.
  const auto lo = std::max(stream_first_, static_cast<std::int64_t>(std::ceil(-offset_s * rate - 1e-6)));
  const auto hi = std::min(newest_frame(), static_cast<std::int64_t>(std::floor((span_s - offset_s) * rate + 1e-6)));
  return newest_frame() - stream_first_ + 1 - std::max<std::int64_t>(0, hi - lo + 1);
}

void OnlineAligner::start_epoch() {
  ++epoch_;
  windows_.done();
  acquisitions_.clear();
  camera_.drop_in_flight();
}

void OnlineAligner::reset() {
  start_epoch();
  mocap_.clear();
  video_ = KeypointSequence{};
  cleaned_ = CleanedKeypoints{};
  ledger_.reset();
  mocap_end_.clear();
  announced_until_ = cleaned_first_ = 0;
  windows_.reset();
  camera_.reset();
  loss_.reset();
  second_look_ = false;
  acquisition_choice_.clear();
  confidence_ = 0;
  lock_.clear();
  state_ = OnlineState::kAcquiring;
}

void OnlineAligner::set_reference(MocapSequence reference) {
  mocap_.set_reference(std::move(reference));
  reset();
}

void OnlineAligner::feed_mocap(const MocapFrame& frame, std::int64_t arrival_t_ns, ClockSource arrival_clock) {
  mocap_.feed(frame);
  sync_.feed_mocap(frame.frame_number, arrival_t_ns, arrival_clock, frame.latency_s);
}

std::vector<AlignmentResult> OnlineAligner::feed_keypoints(const KeypointFrame& frame) {
  const std::int64_t index = frame.video_frame_index;
  sync_.feed_video(index, frame.capture_t_ns, frame.clock, frame.led_level);
  if (video_.frame_count() == 0) {
    stream_first_ = index;
    ledger_.start(index);
    announced_until_ = index;
    windows_.start_at(index);
    camera_.start(index);
    video_.rate_hz = options_.video_rate_hz;
    video_.layout = "canonical";
    video_.image_width_px = options_.intrinsics.width_px;
    video_.image_height_px = options_.intrinsics.height_px;
  }
  // A long gap, or a numbering that went far back (a restarted source): start again. Late frames
  // (already committed) are dropped. In 64 bits: any jump.
  const std::int64_t ahead = index - ledger_.first() - video_.frame_count();
  const bool far_back = index < ledger_.committed_until() - options_.max_video_gap_frames;
  if (!far_back && index < ledger_.committed_until()) return {};
  if (far_back || ahead >= options_.max_video_gap_frames) {
    std::vector<AlignmentResult> out = publish(newest_frame(), true);
    reset();
    append(&out, feed_keypoints(frame));
    return out;
  }
  const int row = row_of(index);
  const std::int64_t mocap_end = mocap_.end_number();
  while (video_.frame_count() <= row) {
    video_.frame_index.push_back(ledger_.first() + video_.frame_count());
    video_.person_count.push_back(0);
    video_.keypoints.resize(video_.keypoints.size() + kJointCount);
    ledger_.add_row();
    mocap_end_.push_back(mocap_end);
  }
  if (const DetectedPerson* p = main_person(frame)) {
    for (int j = 0; j < kJointCount; ++j) video_.keypoints[KeypointSequence::at(row, joint_at(j))] = p->keypoints[static_cast<std::size_t>(j)];
    video_.person_count[static_cast<std::size_t>(row)] = static_cast<std::uint8_t>(std::min<std::size_t>(frame.persons.size(), 255));
  }
  if (state_ == OnlineState::kAcquiring) {
    schedule_acquire();
    std::vector<AlignmentResult> out = options_.external_steps ? std::vector<AlignmentResult>{} : run_acquisitions_inline();
    append(&out, announce_acquiring());
    return out;
  }
  maybe_reacquire();
  return options_.external_steps ? std::vector<AlignmentResult>{} : run_steps_inline();
}

std::vector<AlignmentResult> OnlineAligner::announce_acquiring() {
  std::vector<AlignmentResult> out;
  if (!options_.announce_acquiring || state_ != OnlineState::kAcquiring) return out;
  for (announced_until_ = std::max(announced_until_, ledger_.published_until()); announced_until_ <= newest_frame() - options_.lag_frames; ++announced_until_)
    out.push_back(acquiring_result(row_of(announced_until_)));
  return out;
}

AlignmentResult OnlineAligner::acquiring_result(int row) const {
  AlignmentResult r;
  r.video_frame_index = ledger_.first() + row;
  r.mocap_time_s = kNaN;
  r.state = ResultState::kAcquiring;
  for (int j = 0; j < kJointCount; ++j) {
    const Keypoint2& k = video_.keypoints[KeypointSequence::at(row, joint_at(j))];
    JointAlignment& ja = r.joints[static_cast<std::size_t>(j)];
    ja.projected_px = Eigen::Vector2f(NAN, NAN);
    ja.detected_px = {k.x_px, k.y_px};
    ja.confidence = k.confidence;
    ja.flags = k.confidence > 0 ? kMeasured : 0;
  }
  r.mean_residual_px = -1.0f;
  r.temporal_confidence = static_cast<float>(confidence_);
  return r;
}

std::vector<AlignmentResult> OnlineAligner::run_steps_inline() {
  std::vector<AlignmentResult> out;
  for (;;) {
    append(&out, run_acquisitions_inline());
    if (std::optional<CameraJob> c = prepare_camera()) apply_camera(solve_camera(*c));
    std::optional<WindowJob> w = prepare_window();
    if (!w) return out;
    append(&out, apply_window(solve_window(*w)));
  }
}

bool OnlineAligner::window_blocked() const {
  const std::int64_t next = next_step();
  // A camera refresh in flight must take effect before the step it is due at.
  if (camera_.blocks(next)) return true;
  // A reacquisition replaces the warp from its frame on: no step beyond it before.
  return loss_.lost_since() && next > reacquire_at();
}

std::int64_t OnlineAligner::reacquire_at() const {
  const double after_s = first_look_due() ? options_.reacquire_s : options_.reacquire_again_s;
  return std::max(*loss_.lost_since() + static_cast<std::int64_t>(after_s * options_.video_rate_hz), windows_.last());
}

std::vector<AlignmentResult> OnlineAligner::apply_window(WindowSolution w) {
  if (w.epoch != epoch_ || !windows_.out()) return {};  // stale: reset, acquired again, flushed
  windows_.done();
  const std::int64_t last = std::min(w.end, w.end + options_.step_frames - 1 - commit_lag());
  if (w.ok && w.anchor >= ledger_.first()) {
    update_lock(w, last);
    // Monotone from the last committed frame on, within the warp as it now runs (a reacquisition
    // may have jumped back in mocap time).
    const std::int64_t committed = ledger_.committed_until();
    double floor_s = committed > ledger_.current_from() ? ledger_.warp_s(committed - 1) : -1e300;
    for (std::size_t i = 0; i < w.mocap_time_s.size(); ++i) {
      const std::int64_t index = w.anchor + static_cast<std::int64_t>(i);
      if (index < committed) continue;  // final
      if (row_of(index) >= video_.frame_count()) break;
      floor_s = std::max(floor_s, lock_.locked() ? lock_.at(index) : w.mocap_time_s[i]);
      ledger_.set_warp_s(index, floor_s);
    }
    cleaned_ = std::move(w.cleaned);
    cleaned_first_ = w.anchor;
  }
  std::vector<AlignmentResult> out = commit_until(last, w.end);
  maybe_schedule_camera(w.end);
  maybe_reacquire();
  return out;
}

void OnlineAligner::update_lock(const WindowSolution& w, std::int64_t last) {
  if (!lock_applies()) return;
  // Evidence: the estimates lock_evidence_back_s behind the step's end (each frame once, as the
  // steps come every step_frames); departures: the ones about to be committed.
  const auto back = static_cast<std::int64_t>(std::lround(options_.lock_evidence_back_s * options_.video_rate_hz));
  const std::int64_t rows_end = w.anchor + static_cast<std::int64_t>(w.mocap_time_s.size());  // one past the last row
  // Back from the window's last row: short of its step's frame when the mocap lags the video.
  const std::int64_t solved = rows_end - 1;
  auto estimate = [&](std::int64_t index) { return w.mocap_time_s[static_cast<std::size_t>(index - w.anchor)]; };
  for (std::int64_t index = std::max({w.anchor, ledger_.warp_from(), solved - back - options_.step_frames + 1}); index <= solved - back; ++index)
    lock_.add_evidence(index, estimate(index));
  lock_.refit();
  for (std::int64_t index = std::max(w.anchor, ledger_.committed_until()); index <= last && index < rows_end; ++index) lock_.check_departure(index, estimate(index));
}

std::vector<AlignmentResult> OnlineAligner::commit_overdue(std::int64_t last) {
  return commit_until(std::min(last, newest_frame() - commit_lag()), newest_frame());
}

AlignmentResult OnlineAligner::result_for(int row, double mocap_time_s, int mocap_limit) const {
  AlignmentResult r;
  r.video_frame_index = ledger_.first() + row;
  r.mocap_time_s = mocap_time_s;
  r.state = ResultState::kCommitted;
  const CameraPoseEstimate& camera = *camera_.camera();
  r.camera = {camera.camera, camera.rotation_sd_deg, camera.position_sd_m, options_.acquire.camera.estimate_focal};
  const Projected p = project_at(mocap(), camera.camera, mocap_frame_of(r.mocap_time_s), mocap_limit);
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

std::vector<AlignmentResult> OnlineAligner::commit_until(std::int64_t last, std::int64_t mocap_at) {
  if (state_ == OnlineState::kAcquiring || !camera_.camera()) return {};
  last = std::min(last, newest_frame());
  if (mocap_at != kAllHeld) last = mocap_ready_until(last, mocap_held_at(mocap_at));
  ledger_.commit_until(last, lock_, mocap().start_time_s);
  std::vector<AlignmentResult> out = publish(mocap_at, false);
  trim();
  return out;
}

std::vector<AlignmentResult> OnlineAligner::publish(std::int64_t mocap_at, bool all) {
  std::vector<AlignmentResult> out;
  if (!camera_.camera()) return out;
  const int mocap_limit = mocap_held_at(mocap_at);
  ledger_.publish(all, [&](std::int64_t frame, double mocap_time_s) {
    out.push_back(result_for(row_of(frame), mocap_time_s, mocap_limit));
    loss_.watch(median_joint_residual_px(out.back()), frame);
  });
  return out;
}

std::vector<AlignmentResult> OnlineAligner::commit_burst(std::int64_t last, std::int64_t mocap_at) {
  std::vector<AlignmentResult> out = commit_until(last, mocap_at);
  loss_.restart();
  return out;
}

std::vector<AlignmentResult> OnlineAligner::flush() {
  if (video_.frame_count() == 0) return {};
  const std::int64_t newest = newest_frame();
  // What was scheduled is done first, as the schedule had it (a worker's answer will be stale).
  acquisitions_.recall();
  std::vector<AlignmentResult> out = run_acquisitions_inline();
  if (state_ == OnlineState::kAcquiring) {
    // The input ended before acquisition: align whatever arrived (two seconds at least; with the
    // timing known, one: only the camera to fit, as offline).
    const double min_s = timing_known() ? 1 : 2;
    if (video_.frame_count() < min_s * options_.video_rate_hz || !acquire_now()) return out;
  } else {
    finish_in_flight();
    loss_.forget_loss();  // too late to acquire again
    append(&out, run_steps_inline());  // every step due
    if (newest > windows_.last()) {    // and one to the newest frame
      windows_.start_at(newest - options_.step_frames);
      append(&out, run_steps_inline());
    }
  }
  append(&out, commit_until(newest, kAllHeld));  // the input has ended: all the mocap there is
  append(&out, publish(kAllHeld, true));
  return out;
}

void OnlineAligner::finish_in_flight() {
  // What the workers still hold is done here, as the schedule had it; their answers will be stale.
  std::optional<CameraSolution> camera = camera_.finish_in_flight();
  const bool redo_window = windows_.out();
  start_epoch();
  if (redo_window) windows_.redo();  // its job is prepared again, unchanged
  if (camera) {
    camera->epoch = epoch_;
    camera_.hold(std::move(*camera));
  }
}

int OnlineAligner::mocap_held_at(std::int64_t mocap_at) const {
  return mocap_at == kAllHeld ? mocap().frame_count : arrived_mocap(std::min(mocap_at, newest_frame()));
}

std::int64_t OnlineAligner::mocap_ready_until(std::int64_t last, int mocap_held) const {
  if (mocap_.fixed()) return last;
  // Frames this far behind the newest go out whatever the mocap (it may have stalled).
  const std::int64_t forced = newest_frame() - commit_lag() - static_cast<std::int64_t>(std::lround(options_.mocap_wait_s * options_.video_rate_hz));
  double before = std::numeric_limits<double>::quiet_NaN();
  std::int64_t f = ledger_.committed_until();
  if (f > ledger_.first()) before = ledger_.warp_s(f - 1);
  for (; f <= last; ++f) {
    // The warp the ledger will commit (commit_until's fallbacks): the frame's, the lock's, or a frame on from the last.
    double w = ledger_.warp_s(f);
    if (!std::isfinite(w) && lock_.locked()) w = lock_.at(f);
    if (!std::isfinite(w)) w = std::isfinite(before) ? before + 1.0 / options_.video_rate_hz : mocap().start_time_s;
    if (f > forced && mocap_frame_of(w) + 1 >= mocap_held) break;  // its mocap (and the next frame, to interpolate) is not here
    before = w;
  }
  return f - 1;
}

int OnlineAligner::arrived_mocap(std::int64_t index) const {
  const int row = row_of(index);
  if (row < 0 || row >= static_cast<int>(mocap_end_.size())) return mocap().frame_count;
  return mocap_.frames_before(mocap_end_[static_cast<std::size_t>(row)]);
}

void OnlineAligner::trim() {
  // Keep the rows a window and a camera refresh need behind the committed frame, and against a
  // reference a second look's span after a loss; drop older ones in chunks.
  double keep_s = options_.window_s + options_.camera_history_s;
  if (mocap_.fixed()) keep_s = std::max(keep_s, options_.reacquire_span_s);
  const std::int64_t keep_from = ledger_.committed_until() - static_cast<std::int64_t>(keep_s * options_.video_rate_hz);
  const std::int64_t excess = keep_from - ledger_.first();
  if (excess < 300) return;
  const auto n = static_cast<std::size_t>(excess);
  erase_front(video_.frame_index, n);
  erase_front(video_.person_count, n);
  erase_front(video_.keypoints, n * kJointCount);
  erase_front(mocap_end_, n);
  ledger_.drop_front(excess);
}

}  // namespace mvalign
