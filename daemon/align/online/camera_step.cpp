// The camera step of the online aligner: a warm-started refresh on recent committed frames, or a
// relocalisation from scratch when their residual says the camera moved.
#include <algorithm>

#include "align/online/online_aligner.hpp"
#include "align/pipeline/frame_joints.hpp"

namespace mvalign {

std::optional<CameraJob> OnlineAligner::prepare_camera() {
  if (!camera_out_ || camera_handed_ || !camera_job_) return std::nullopt;
  camera_handed_ = true;
  return camera_job_;
}

// At the schedule's frame (last_camera_), from the state then: the same job whenever it runs.
void OnlineAligner::schedule_camera() {
  if (!camera_ || camera_out_) return;
  const double rate = options_.video_rate_hz;
  const int arrived = arrived_mocap(last_camera_);  // the schedule's frame, whenever this runs
  // Mocap joints and detections of committed frames from `history_s` back (camera_frames of them).
  auto correspondences = [&](double history_s, std::int64_t* from) {
    *from = std::max({first_index_, warp_from_, camera_from_, committed_until_ - static_cast<std::int64_t>(history_s * rate)});
    std::vector<Correspondence> out;
    const std::int64_t count = committed_until_ - *from;
    if (count < 30) return out;
    const std::int64_t step = std::max<std::int64_t>(1, count / options_.acquire.camera_frames);
    for (std::int64_t index = *from; index < committed_until_; index += step) {
      const int r = row_of(index);
      append_correspondences(mocap_, mocap_frame_of(warp_s_[static_cast<std::size_t>(r)]),
                             usable_detections(video_, r, options_.acquire.min_detection_confidence), &out, arrived);
    }
    return out;
  };
  CameraJob job;
  job.epoch = epoch_;
  job.intrinsics = options_.intrinsics;
  std::int64_t recent_from = 0;
  std::vector<Correspondence> recent = correspondences(options_.relocalise_history_s, &recent_from);
  if (recent.size() < 12) return;
  const McmcCameraOptions& base = options_.acquire.camera;
  job.recent_px = mean_clamped_distance(camera_->camera, recent, base.clamp_px);
  if (job.recent_px > options_.relocalise_ratio * std::max(camera_level_px_, 2.0)) {
    if (++high_residuals_ < 2) return;  // once may be the warp's fault; twice, the camera moved
    job.relocalise = true;
    job.from = recent_from;
    job.correspondences = std::move(recent);
    job.starts = camera_starts(job.correspondences, options_.acquire.camera_starts, mean_head_height_m(mocap_));
    job.starts.insert(job.starts.begin(), camera_->camera.cam_from_world);
    job.mcmc = base;
    state_ = OnlineState::kRelocalising;
  } else {
    high_residuals_ = 0;
    std::int64_t from = 0;
    job.correspondences = correspondences(options_.camera_history_s, &from);
    job.current_px = mean_clamped_distance(camera_->camera, job.correspondences, base.clamp_px);
    job.starts = {camera_->camera.cam_from_world};
    job.mcmc = warm_start(base, 1);
  }
  camera_out_ = true;
  camera_handed_ = false;
  camera_effect_at_ = last_camera_ + options_.camera_delay_frames;
  camera_job_ = std::move(job);
}

CameraSolution OnlineAligner::solve_camera(const CameraJob& job) {
  CameraSolution out;
  out.epoch = job.epoch;
  out.relocalise = job.relocalise;
  out.from = job.from;
  out.current_px = job.current_px;
  out.recent_px = job.recent_px;
  if (Result<CameraPoseEstimate> est = estimate_camera_mcmc(job.correspondences, job.intrinsics, job.starts, job.mcmc)) out.estimate = *est;
  return out;
}

void OnlineAligner::apply_camera(CameraSolution solution) {
  if (solution.epoch != epoch_ || !camera_out_ || held_camera_) return;  // stale
  held_camera_ = std::move(solution);
}

void OnlineAligner::use_held_camera() {
  const CameraSolution s = std::move(*held_camera_);
  held_camera_.reset();
  camera_job_.reset();
  camera_out_ = false;
  if (s.relocalise) {
    if (s.estimate) {
      camera_ = *s.estimate;
      camera_level_px_ = s.estimate->mean_distance_px;
      camera_from_ = s.from;  // refreshes fit the moved camera's frames only
      ++relocalisations_;
    }
    high_residuals_ = 0;
    state_ = OnlineState::kTracking;
    return;
  }
  if (s.estimate && s.estimate->mean_distance_px < s.current_px) camera_ = *s.estimate;
  // The level the newest frames are held to, on the camera now in use.
  camera_level_px_ = 0.8 * camera_level_px_ + 0.2 * std::min(s.recent_px, s.estimate ? s.estimate->mean_distance_px : s.recent_px);
}

}  // namespace mvalign
