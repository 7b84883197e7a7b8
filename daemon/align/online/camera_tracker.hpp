// The live camera: refreshed every few seconds by a warm-started MCMC on recent committed
// frames, relocalised from scratch when the newest frames' residual says it moved. Its steps are
// jobs (CameraJob, online_aligner.hpp) scheduled at a frame, solved anywhere, and held until the
// window step they were scheduled for, so that results do not depend on when a worker finishes.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <vector>

#include "align/online/online_jobs.hpp"
#include "align/spatial/camera_pose.hpp"
#include "core/sequence.hpp"

namespace mvalign {

struct CameraTrackingOptions {
  double every_s = 5;               // refresh period [s of video]
  int delay_frames = 30;            // a refresh takes effect this many video frames after it is scheduled
  double history_s = 30;            // committed frames a refresh fits [s]
  double relocalise_history_s = 10; // the camera is judged (and relocalised) on the newest this much [s]
  double relocalise_ratio = 2.5;    // their residual over its running level that means a moved camera
  int camera_frames = 60;           // frames spread over a history, for the fit
  double video_rate_hz = 30;
  McmcCameraOptions mcmc;
  CameraStartOptions starts;        // a relocalisation's search
};

class CameraTracker {
 public:
  // Appends the correspondences of one committed video frame (its mocap joints and detections).
  using Gather = std::function<void(std::int64_t frame, std::vector<Correspondence>* out)>;

  explicit CameraTracker(const CameraTrackingOptions& options) : options_(options) {}

  const std::optional<CameraPoseEstimate>& camera() const { return camera_; }
  int relocalisations() const { return relocalisations_; }
  bool relocalising() const { return out_ && job_ && job_->relocalise; }

  void start(std::int64_t frame);   // the first video frame: the schedule counts from it
  void reset();
  // An acquisition's camera; `schedule_from` (the first acquisition) restarts the schedule there.
  void install(const CameraPoseEstimate& camera, std::optional<std::int64_t> schedule_from);

  // Called at each window step's frame: schedules a refresh when one is due. `earliest` is the
  // first frame of the warp as it now runs, `committed_until` the next frame to commit.
  void maybe_schedule(std::int64_t step_frame, std::uint64_t epoch, std::int64_t earliest, std::int64_t committed_until,
                      const Gather& gather, const Intrinsics& intrinsics, const MocapSequence& mocap);

  std::optional<CameraJob> prepare();  // the scheduled job, once, for the caller to solve
  static CameraSolution solve(const CameraJob& job);
  void apply(CameraSolution solution, std::uint64_t epoch);  // held until it takes effect
  // A step at `next_step` must wait for a refresh that is due to take effect before it.
  bool blocks(std::int64_t next_step) const { return out_ && !held_ && next_step >= effect_at_; }
  void take_effect_before(std::int64_t next_step);  // a held refresh due by then takes effect
  void drop_in_flight();                             // the aligner's state moved on (a new epoch)
  // At the end of input: what is in flight, solved here if it must be; hold it again afterwards.
  std::optional<CameraSolution> finish_in_flight();
  void hold(CameraSolution solution);

 private:
  void schedule(std::uint64_t epoch, std::int64_t earliest, std::int64_t committed_until, const Gather& gather,
                const Intrinsics& intrinsics, const MocapSequence& mocap);
  std::vector<Correspondence> gather_since(double history_s, std::int64_t earliest, std::int64_t committed_until, const Gather& gather,
                                           std::int64_t* from) const;
  void use_held();

  CameraTrackingOptions options_;
  std::optional<CameraPoseEstimate> camera_;
  double level_px_ = 0;             // running level of the newest frames' residual under the camera in use
  int high_residuals_ = 0, relocalisations_ = 0;
  std::int64_t from_ = 0;           // first frame a refresh may fit: the camera moved before it
  std::int64_t last_ = 0;           // frame of the last scheduled refresh
  bool out_ = false, handed_ = false;  // a job scheduled and not yet in effect; it went to the caller
  std::optional<CameraJob> job_;       // kept for the end of input
  std::optional<CameraSolution> held_;
  std::int64_t effect_at_ = 0;      // the window step from which the held refresh counts
};

}  // namespace mvalign
