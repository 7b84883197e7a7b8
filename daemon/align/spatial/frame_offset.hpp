// Paper section 3.5: after time and camera, a per-frame 2D offset moves the projected mocap onto
// the detections (the median residual). Beyond the paper, for a video performer who is not the
// mocap performer (another take, another person), we also fit a per-frame scale about the body:
// that performer stands nearer or farther than the mocap says, which an offset alone cannot
// absorb. The scale is smoothed over time (the distance changes slowly) and bounded.
#pragma once

#include <Eigen/Core>
#include <array>
#include <vector>

#include "core/joints.hpp"
#include "core/status.hpp"

namespace mvalign {

struct FrameOffsetOptions {
  bool fit_scale = false;             // measured: helps another performer, costs the same performer
  int scale_window_frames = 45;       // median of the per-frame scale over +- this [video frames]
  double max_scale_change = 0.2;      // the scale stays within 1 +- this
  int min_joints = 3;                 // fewer usable joints: no offset for that frame
  Status check() const;
};

// Per frame: projected mocap joints and detections [px]; `usable` marks pairs to use.
struct FramePairs {
  std::array<Eigen::Vector2d, kJointCount> projected_px;
  std::array<Eigen::Vector2d, kJointCount> detected_px;
  std::array<bool, kJointCount> usable{};
};

// corrected = centre + scale * (projected - centre) + offset, with centre the frame's median
// projected joint.
struct FrameCorrection {
  Eigen::Vector2d centre_px = Eigen::Vector2d::Zero();
  double scale = 1;
  Eigen::Vector2d offset_px = Eigen::Vector2d::Zero();
  Eigen::Vector2d apply(const Eigen::Vector2d& projected) const { return centre_px + scale * (projected - centre_px) + offset_px; }
};

std::vector<FrameCorrection> fit_frame_corrections(const std::vector<FramePairs>& frames, const FrameOffsetOptions& options);

}  // namespace mvalign
