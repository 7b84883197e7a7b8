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
    append_correspondences(mocap(), mocap_frame_of(ledger_.warp_s(index)),
                           usable_detections(video_, row_of(index), options_.acquire.min_detection_confidence), out, arrived);
  };
  camera_.maybe_schedule(step_frame, epoch_, ledger_.current_from(), ledger_.committed_until(), gather, options_.intrinsics, mocap());
}

}  // namespace mvalign
