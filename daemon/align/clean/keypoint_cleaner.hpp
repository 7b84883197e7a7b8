// Cleaning of detected 2D joints (paper section 3.1.2; step 1 of the offline method): a
// constant-velocity Kalman filter per joint with Mahalanobis gating of outliers, a left/right
// swap test, short-gap filling, confidence-weighted measurement noise, and RTS smoothing (with
// the outliers decided again against the smoothed track).
//
// The x and y axes share one 2x2 covariance: with isotropic measurement noise and separable
// process noise their covariances are identical, so each step costs a few dozen flops.
#pragma once

#include <cstdint>
#include <vector>

#include "core/messages.hpp"
#include "core/sequence.hpp"
#include "core/status.hpp"

namespace mvalign {

struct KeypointCleanerOptions {
  double measurement_sd_px = 4.0;     // detector noise at confidence 1 [px]
  double min_confidence = 0.05;       // below: treated as not detected
  double confidence_floor = 0.2;      // noise sd scales by 1 / max(confidence, floor)
  double acceleration_sd_px = 1.5;    // process noise: random acceleration [px / frame^2]
  double gate_chi2 = 9.21;            // 99% of chi-square(2): innovations beyond are outliers
  int max_gap_frames = 8;             // gaps up to this long are filled by the model
  int reinit_after_rejections = 4;    // consecutive rejections that restart the track there
  double swap_margin = 2.0;           // mirrored assignment must be this much cheaper (chi-square units)
  bool smooth = true;                 // RTS smoothing (offline); false: filter only (causal)
  // With smoothing: decide the outliers again against the smoothed track, then filter and smooth
  // once more with those decisions. The forward gate rejects more of what lies ahead of a lagging
  // prediction in fast motion than of what lies behind, which biases the cleaned joints late
  // (3-4 ms on the simulated CPM-like detections); the smoothed track has no such side. Off by
  // default: the sub-frame timing now reads the detector's own measurements (no lag there), and
  // on the style pairs of tests/eval/time_table.py it sent one of ten 4.3 s further off (it helped
  // the repeated motion: max 845 ms against 2446).
  bool symmetric_gate = false;
  Status check() const;
};

struct CleanedKeypoints {
  KeypointSequence keypoints;          // cleaned positions; confidence 0 where still missing
  std::vector<std::uint8_t> flags;     // JointFlags per [row * kJointCount + joint]
  int rejected = 0, swapped = 0, filled = 0;
};

// Cleans each joint track of `input`. Rows are taken as consecutive frames: a gap in
// frame_index counts as that many missing frames.
Result<CleanedKeypoints> clean_keypoints(const KeypointSequence& input, const KeypointCleanerOptions& options = {});

}  // namespace mvalign
