// One frame's joints as every fit uses them (offline rounds, window steps, camera refreshes,
// reacquisition checks): which detections count, the mocap-detection correspondences of a frame,
// and how well one frame fits.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <vector>

#include "align/pipeline/warp_tools.hpp"
#include "align/spatial/camera_pose.hpp"
#include "core/messages.hpp"
#include "core/sequence.hpp"

namespace mvalign {

// A frame's detections [px] and which of them a fit may use: confidence of at least
// `min_confidence` and, where the cleaning's flags are given (flags[KeypointSequence::at(row,
// joint)]), measured, i.e. not filled in or rejected by the Kalman filter.
struct FrameDetections {
  std::array<Eigen::Vector2d, kJointCount> px = zero_per_joint<Eigen::Vector2d>();
  std::array<bool, kJointCount> usable{};
};
FrameDetections usable_detections(const KeypointSequence& kp, int row, double min_confidence,
                                  const std::vector<std::uint8_t>* flags = nullptr);

// Appends the frame's usable detections (moved by -shift_px) paired with the mocap joints at
// `mocap_frame` (`mocap_limit` as for mocap_joints_at).
void append_correspondences(const MocapSequence& mocap, double mocap_frame, const FrameDetections& d,
                            std::vector<Correspondence>* out, int mocap_limit = -1,
                            const Eigen::Vector2d& shift_px = Eigen::Vector2d::Zero());

// How one frame fits: offset_fit_cost (subframe_shift.hpp) of its usable detections that have a
// projection [px, summed], and how many joints that is.
struct FrameFit {
  double cost_px = 0;
  int joints = 0;
};
FrameFit frame_fit(const FrameDetections& d, const Projected& p, double clamp_px);

}  // namespace mvalign
