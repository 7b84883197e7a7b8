#include "align/online/camera_tracker.hpp"

#include <algorithm>

#include "align/pipeline/warp_tools.hpp"

namespace mvalign {

void CameraTracker::start(std::int64_t frame) { last_ = from_ = frame; }

void CameraTracker::reset() {
  drop_in_flight();
  camera_.reset();
  level_px_ = 0;
  high_residuals_ = 0;
  last_ = from_ = 0;
}

void CameraTracker::install(const CameraPoseEstimate& camera, std::optional<std::int64_t> schedule_from) {
  camera_ = camera;
  level_px_ = camera.mean_distance_px;
  if (schedule_from) last_ = *schedule_from;
}

void CameraTracker::maybe_schedule(std::int64_t step_frame, std::uint64_t epoch, std::int64_t earliest, std::int64_t committed_until,
                                   const Gather& gather, const Intrinsics& intrinsics, const MocapSequence& mocap) {
  if (step_frame - last_ < static_cast<std::int64_t>(options_.every_s * options_.video_rate_hz)) return;
  last_ = step_frame;
  schedule(epoch, earliest, committed_until, gather, intrinsics, mocap);
}

// Mocap joints and detections of committed frames from `history_s` back (camera_frames of them).
std::vector<Correspondence> CameraTracker::gather_since(double history_s, std::int64_t earliest, std::int64_t committed_until,
                                                        const Gather& gather, std::int64_t* from) const {
  *from = std::max({earliest, from_, committed_until - static_cast<std::int64_t>(history_s * options_.video_rate_hz)});
  std::vector<Correspondence> out;
  const std::int64_t count = committed_until - *from;
  if (count < 30) return out;
  const std::int64_t step = std::max<std::int64_t>(1, count / options_.camera_frames);
  for (std::int64_t index = *from; index < committed_until; index += step) gather(index, &out);
  return out;
}

// At the schedule's frame (last_), from the state then: the same job whenever it runs.
void CameraTracker::schedule(std::uint64_t epoch, std::int64_t earliest, std::int64_t committed_until, const Gather& gather,
                             const Intrinsics& intrinsics, const MocapSequence& mocap) {
  if (!camera_ || out_) return;
  CameraJob job;
  job.epoch = epoch;
  job.intrinsics = intrinsics;
  std::int64_t recent_from = 0;
  std::vector<Correspondence> recent = gather_since(options_.relocalise_history_s, earliest, committed_until, gather, &recent_from);
  if (recent.size() < 12) return;
  job.recent_px = mean_clamped_distance(camera_->camera, recent, options_.mcmc.clamp_px);
  if (job.recent_px > options_.relocalise_ratio * std::max(level_px_, 2.0)) {
    if (++high_residuals_ < 2) return;  // once may be the warp's fault; twice, the camera moved
    job.relocalise = true;
    job.from = recent_from;
    job.correspondences = std::move(recent);
    job.starts = camera_starts(job.correspondences, options_.starts, mean_head_height_m(mocap));
    job.starts.insert(job.starts.begin(), camera_->camera.cam_from_world);
    job.mcmc = options_.mcmc;
  } else {
    high_residuals_ = 0;
    std::int64_t from = 0;
    job.correspondences = gather_since(options_.history_s, earliest, committed_until, gather, &from);
    job.current_px = mean_clamped_distance(camera_->camera, job.correspondences, options_.mcmc.clamp_px);
    job.starts = {camera_->camera.cam_from_world};
    job.mcmc = warm_start(options_.mcmc, 1);
  }
  out_ = true;
  handed_ = false;
  effect_at_ = last_ + options_.delay_frames;
  job_ = std::move(job);
}

std::optional<CameraJob> CameraTracker::prepare() {
  if (!out_ || handed_ || !job_) return std::nullopt;
  handed_ = true;
  return job_;
}

CameraSolution CameraTracker::solve(const CameraJob& job) {
  CameraSolution out;
  out.epoch = job.epoch;
  out.relocalise = job.relocalise;
  out.from = job.from;
  out.current_px = job.current_px;
  out.recent_px = job.recent_px;
  if (Result<CameraPoseEstimate> est = estimate_camera_mcmc(job.correspondences, job.intrinsics, job.starts, job.mcmc)) out.estimate = *est;
  return out;
}

void CameraTracker::apply(CameraSolution solution, std::uint64_t epoch) {
  if (solution.epoch != epoch || !out_ || held_) return;  // stale
  held_ = std::move(solution);
}

void CameraTracker::take_effect_before(std::int64_t next_step) {
  if (held_ && next_step >= effect_at_) use_held();
}

void CameraTracker::use_held() {
  const CameraSolution s = std::move(*held_);
  held_.reset();
  job_.reset();
  out_ = false;
  if (s.relocalise) {
    if (s.estimate) {
      camera_ = *s.estimate;
      level_px_ = s.estimate->mean_distance_px;
      from_ = s.from;  // refreshes fit the moved camera's frames only
      ++relocalisations_;
    }
    high_residuals_ = 0;
    return;
  }
  if (s.estimate && s.estimate->mean_distance_px < s.current_px) camera_ = *s.estimate;
  // The level the newest frames are held to, on the camera now in use.
  level_px_ = 0.8 * level_px_ + 0.2 * std::min(s.recent_px, s.estimate ? s.estimate->mean_distance_px : s.recent_px);
}

void CameraTracker::drop_in_flight() {
  out_ = handed_ = false;
  job_.reset();
  held_.reset();
}

std::optional<CameraSolution> CameraTracker::finish_in_flight() {
  if (!out_) return std::nullopt;
  return held_ ? std::move(*held_) : solve(*job_);
}

void CameraTracker::hold(CameraSolution solution) {
  out_ = true;
  held_ = std::move(solution);
}

}  // namespace mvalign
