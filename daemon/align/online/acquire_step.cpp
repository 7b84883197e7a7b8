// Acquisition as a step of the online aligner: the offline method on the first `acquire_s` of
// video (retried while its offset is not confident), or again on the video since a loss. Each
// attempt is scheduled at a fixed frame and built from what had arrived by then, so a worker may
// solve it late without changing what it finds.
#include <algorithm>
#include <array>
#include <cmath>

#include "align/online/keypoint_rows.hpp"
#include "align/online/online_aligner.hpp"
#include "align/pipeline/frame_joints.hpp"
#include "align/pipeline/warp_tools.hpp"

namespace mvalign {

void OnlineAligner::schedule_acquire() {
  const int rows = video_.frame_count();
  const double seconds = synced() ? options_.sync_acquire_s : options_.acquire_s;
  const int first_rows = static_cast<int>(seconds * options_.video_rate_hz);
  if (rows < first_rows || mocap().frame_count < 0.5 * seconds * mocap().rate_hz) return;
  // Retry every `acquire_retry_s` of video, not every frame.
  const int retry = std::max(1, static_cast<int>(options_.acquire_retry_s * options_.video_rate_hz));
  if ((rows - first_rows) % retry != 0) return;
  acquisitions_.push(first_acquire_job(rows >= 3 * first_rows));  // waited long enough: take what it finds
}

AcquireJob OnlineAligner::acquire_job(std::int64_t at, std::int64_t first, KeypointSequence video, MocapSequence mocap,
                                      bool again, bool accept_any) const {
  AcquireJob job;
  job.epoch = epoch_;
  job.at = at;
  job.first = first;
  job.again = again;
  job.accept_any = accept_any;
  job.mocap = std::move(mocap);
  job.video = std::move(video);
  job.video_rate_hz = options_.video_rate_hz;
  job.intrinsics = options_.intrinsics;
  if (camera_.camera()) job.start = camera_.camera()->camera.cam_from_world;
  job.known_mocap_time_s = synced_mocap_time_s(first, job.video.frame_count());
  job.align = options_.acquire;
  // Again after a loss the camera is known and windows wait for the answer: the best screened
  // start only (each finalist is a whole alignment; an hour at 20 x fell 6 s behind with two).
  if (again) job.align.max_finalists = 1;
  job.min_confidence = options_.min_confidence;
  job.min_inliers = options_.min_inliers;
  return job;
}

AcquireJob OnlineAligner::first_acquire_job(bool accept_any) const {
  return acquire_job(newest_frame(), ledger_.first(), video_, mocap(), false, accept_any);
}

void OnlineAligner::maybe_reacquire() {
  if (!loss_.lost_since() || windows_.out() || !acquisitions_.empty()) return;
  // At a fixed frame, once the steps before it are done: the same data whatever the timing.
  const std::int64_t at = reacquire_at();
  if (newest_frame() < at || next_step() <= at) return;
  const int rows = static_cast<int>(at - std::max(ledger_.first(), *loss_.lost_since()) + 1);
  start_epoch();  // what is in flight belongs to the warp that was lost
  windows_.start_at(at);
  // The mocap that had arrived with frame `at`, not what came in since.
  MocapSequence arrived_then = mocap();
  if (const int arrived = arrived_mocap(at); arrived < arrived_then.frame_count) {
    arrived_then.frame_count = arrived;
    arrived_then.joint_in_world_m.resize(static_cast<std::size_t>(arrived) * kJointCount);
    arrived_then.valid.resize(static_cast<std::size_t>(arrived) * kJointCount);
  }
  const int first = row_of(at) - rows + 1;
  acquisitions_.push(acquire_job(at, ledger_.first() + first, rows_of(video_, first, rows), std::move(arrived_then), true, true));
}

std::optional<AcquireJob> OnlineAligner::prepare_acquire() {
  return acquisitions_.hand_out();  // a copy: the end of input may have to solve it here
}

AcquireSolution OnlineAligner::solve_acquire(const AcquireJob& job) {
  AcquireSolution out{job.epoch, job.at, std::nullopt};
  const AlignInput in{&job.mocap, &job.video, job.video_rate_hz, job.intrinsics, job.start,
                      job.known_mocap_time_s.empty() ? nullptr : &job.known_mocap_time_s};
  Result<AlignmentRecord> rec = align_offline(in, job.align);
  if (!rec) return out;
  // A head-height offset of low confidence may be a wrong peak: wait for more video.
  if (!job.accept_any && rec->global.confidence < job.min_confidence && rec->start.rfind("head-height", 0) == 0) return out;
  // A camera that fits few joints: the warp is wrong somewhere (too little video to tell).
  if (!job.accept_any && rec->camera.inlier_fraction < job.min_inliers) return out;
  out.record = std::move(*rec);
  return out;
}

std::vector<AlignmentResult> OnlineAligner::apply_acquire(AcquireSolution solution) {
  std::optional<AcquireJob> taken = acquisitions_.take(solution, epoch_);
  if (!taken) return {};  // stale
  const AcquireJob job = std::move(*taken);
  if (!job.again && !solution.record) return {};  // still acquiring: the next attempt will tell
  if (solution.record) install_acquisition(job, std::move(*solution.record));
  return commit_burst(job.at - commit_lag(), job.at);
}

namespace {

// How well a camera and a warp fit a stretch of video: the median over frames of the mean joint
// distance from detection to projection after the frame's median offset, clamped (step 6's
// offset, the camera's robust cost) [px].
double stretch_fit_px(const AcquireJob& job, const CameraCalibration& cam, const std::vector<double>& mocap_time_s, double min_confidence,
                      double clamp_px) {
  std::vector<double> per_frame;
  for (int i = 0; i < job.video.frame_count(); ++i) {
    const double t = mocap_time_s[static_cast<std::size_t>(i)];
    if (!std::isfinite(t)) continue;
    const Projected p = project_at(job.mocap, cam, (t - job.mocap.start_time_s) * job.mocap.rate_hz, job.mocap.frame_count);
    const FrameFit fit = frame_fit(usable_detections(job.video, i, min_confidence), p, clamp_px);
    if (fit.joints >= 3) per_frame.push_back(fit.cost_px / fit.joints);
  }
  return per_frame.empty() ? 1e9 : median_of(per_frame);
}

}  // namespace

bool OnlineAligner::keeps_warp(const AcquireJob& job, const AlignmentRecord& rec) const {
  // Both over the frames the warp in use has reached.
  const auto rows = static_cast<std::size_t>(job.video.frame_count());
  std::vector<double> current(rows, NAN), found(rows, NAN), gaps_s;
  for (std::size_t i = 0; i < rows; ++i) {
    const std::int64_t index = job.first + static_cast<std::int64_t>(i);
    if (index < ledger_.current_from() || !ledger_.holds(index)) continue;
    current[i] = ledger_.warp_s(index);
    if (!std::isfinite(current[i])) continue;
    found[i] = rec.frames[i].mocap_time_s;
    if (index < ledger_.committed_until()) gaps_s.push_back(std::abs(found[i] - current[i]));
  }
  if (!gaps_s.empty() && median_of(gaps_s) <= options_.reacquire_agree_s) return true;  // the same warp
  // Another warp: taken only if it fits the video clearly better (an alignment of 20 s of
  // another performer can itself go wrong: one put the warp 3 s ahead).
  const double min_confidence = options_.acquire.min_detection_confidence, clamp_px = options_.acquire.camera.clamp_px;
  return stretch_fit_px(job, rec.camera.camera, found, min_confidence, clamp_px) >
         options_.reacquire_better * stretch_fit_px(job, camera_.camera()->camera, current, min_confidence, clamp_px);
}

void OnlineAligner::install_acquisition(const AcquireJob& job, AlignmentRecord rec) {
  if (job.again && keeps_warp(job, rec)) {
    // The residuals rose for another reason (another performer's pose, a stretch the mocap does
    // not match): the warp stands, and the level they are watched against is the one from now.
    ++confirmed_losses_;
    loss_.relevel();
    return;
  }
  lock_.clear();  // a new warp: its line, if any, is for the windows to find
  if (job.again) {
    ++reacquisitions_;
    ledger_.start_warp_at_next_commit();
  } else {
    start_epoch();  // later attempts still queued are not needed
    confidence_ = rec.global.confidence;
    options_.intrinsics = rec.camera.camera.intrinsics;  // with the focal length if it was estimated
    windows_.start_at(job.at);
    state_ = OnlineState::kTracking;
  }
  camera_.install(rec.camera, job.again ? std::nullopt : std::optional<std::int64_t>(job.at));
  // The acquisition's warp is the lock's first evidence: if it is a line, frames go out on it.
  if (lock_applies()) {
    for (int i = 0; i < job.video.frame_count(); ++i) lock_.add_evidence(job.first + i, rec.frames[static_cast<std::size_t>(i)].mocap_time_s);
    lock_.refit();
  }
  // Committed frames are final; the others take the new warp.
  for (int i = 0; i < job.video.frame_count(); ++i) {
    const std::int64_t index = job.first + i;
    if (index < std::max(ledger_.committed_until(), ledger_.first()) || !ledger_.holds(index)) continue;
    ledger_.set_warp_s(index, lock_.locked() ? lock_.at(index) : rec.frames[static_cast<std::size_t>(i)].mocap_time_s);
  }
  cleaned_ = std::move(rec.cleaned);
  cleaned_first_ = job.first;
}

std::vector<AlignmentResult> OnlineAligner::run_acquisitions_inline() {
  std::vector<AlignmentResult> out;
  while (!acquisitions_.empty() && !acquisitions_.handed()) append(&out, apply_acquire(solve_acquire(acquisitions_.front())));
  return out;
}

bool OnlineAligner::acquire_now() {
  const AcquireJob job = first_acquire_job(true);
  AcquireSolution s = solve_acquire(job);
  if (!s.record) return false;
  install_acquisition(job, std::move(*s.record));
  return true;
}

}  // namespace mvalign
