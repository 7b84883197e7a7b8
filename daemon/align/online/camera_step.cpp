// The camera step of the online aligner: the CameraTracker's jobs, and the committed frames they
// fit.
#include "align/online/online_aligner.hpp"
#include "align/pipeline/frame_joints.hpp"

namespace mvalign {

std::optional<CameraJob> OnlineAligner::prepare_camera() { return camera_.prepare(); }

CameraSolution OnlineAligner::solve_camera(const CameraJob& job) { return CameraTracker::solve(job); }

void OnlineAligner::apply_camera(CameraSolution solution) { camera_.apply(std::move(solution), epoch_); }

void OnlineAligner::maybe_schedule_camera(std::int64_t step_frame) {
  const int arrived = arrived_mocap(step_frame);  // the schedule's frame, whenever the job runs
  const CameraTracker::Gather gather = [&](std::int64_t index, std::vector<Correspondence>* out) {
    const int r = row_of(index);
    append_correspondences(mocap(), mocap_frame_of(warp_s_[static_cast<std::size_t>(r)]),
                           usable_detections(video_, r, options_.acquire.min_detection_confidence), out, arrived);
  };
  camera_.maybe_schedule(step_frame, epoch_, std::max(first_index_, warp_from_), committed_until_, gather, options_.intrinsics, mocap());
}

}  // namespace mvalign
