#include "align/pipeline/frame_joints.hpp"

#include "align/pipeline/subframe_shift.hpp"

namespace mvalign {

FrameDetections usable_detections(const KeypointSequence& kp, int row, double min_confidence, const std::vector<std::uint8_t>* flags) {
  FrameDetections d;
  for (int j = 0; j < kJointCount; ++j) {
    const auto k = static_cast<std::size_t>(j);
    const std::size_t at = KeypointSequence::at(row, joint_at(j));
    const Keypoint2& key = kp.keypoints[at];
    d.px[k] = {key.x_px, key.y_px};
    d.usable[k] = key.confidence >= min_confidence && (!flags || ((*flags)[at] & kMeasured));
  }
  return d;
}

void append_correspondences(const MocapSequence& mocap, double mocap_frame, const FrameDetections& d, std::vector<Correspondence>* out,
                            int mocap_limit, const Eigen::Vector2d& shift_px) {
  std::array<Eigen::Vector3d, kJointCount> joints;
  std::array<bool, kJointCount> valid;
  mocap_joints_at(mocap, mocap_frame, &joints, &valid, mocap_limit);
  for (std::size_t k = 0; k < static_cast<std::size_t>(kJointCount); ++k)
    if (valid[k] && d.usable[k]) out->push_back({joints[k], d.px[k] - shift_px, 1.0});
}

FrameFit frame_fit(const FrameDetections& d, const Projected& p, double clamp_px) {
  std::array<bool, kJointCount> use{};
  FrameFit fit;
  for (std::size_t k = 0; k < static_cast<std::size_t>(kJointCount); ++k) {
    use[k] = d.usable[k] && p.ok[k];
    fit.joints += use[k];
  }
  fit.cost_px = offset_fit_cost(d.px, p.px, use, clamp_px);
  return fit;
}

}  // namespace mvalign
