// Left/right labels of a detector's limbs, put right against the mocap's projection. 2D pose
// detectors (MediaPipe, OpenPose) often swap the left and right leg, or arm, for a second or more
// when the body is seen side-on; the Kalman cleaner's swap test (continuity) cannot see a swap
// that starts where a track does or lasts longer than its gate. Where the mocap's projection at
// about the right moment is known, the labelling that fits it is the right one: the two legs lie
// apart across the image far more than they move in the time the warp may be off.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "core/sequence.hpp"

namespace mvalign {

struct LimbLabelOptions {
  double min_confidence = 0.3;  // detections used, as the fits do
  // The mirrored labelling must fit this much better (its summed distance over the chain, after
  // the frame's offset, below this share of the given one's) to swap: a leg crossing the other
  // fits either way about equally and keeps its labels.
  double swap_ratio = 0.5;
};

// Swaps the labels of each limb chain (elbow and wrist; knee and ankle) of row i of `keypoints`
// where the mirrored labels fit projected_px(i) (kJointCount x 2 [px] per row, row i of
// `projected`: 2 * kJointCount columns) clearly better. Returns how many chains it swapped.
int match_limb_labels(KeypointSequence* keypoints, const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>& projected,
                      const LimbLabelOptions& options = {});

}  // namespace mvalign
