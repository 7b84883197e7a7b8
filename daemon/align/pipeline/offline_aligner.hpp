// The paper's whole method on recorded sequences (its section 3; docs/architecture.md):
//   1. clean the detected 2D joints (Kalman + RTS), fill short mocap gaps;
//   2. global temporal alignment from head height (or a sync box's timestamps);
//   3. camera pose by MCMC on correspondences spread over the sequence, from each of a few
//      candidate first warps (the head-height map, its next-best peaks, a camera-free coarse CTW);
//   4. canonical time warping between projected mocap joints and detected joints, banded around
//      the current warp;
//   5. re-estimate the camera with the new warp; repeat 4-5 until the warp stops changing;
//   6. a per-frame 2D offset (the median residual), the camera refitted under the offsets;
//   7. sub-frame refinement of the warp;
//   8. recorded together (one performance, two recordings: pairing.cpp): the warp is a line,
//      offset + clock drift, fitted robustly to the CTW warp and refined sub-frame instead of 7.
// Each stage is a function of its own: offline_stages.hpp.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "align/clean/keypoint_cleaner.hpp"
#include "align/spatial/camera_pose.hpp"
#include "align/spatial/frame_offset.hpp"
#include "align/temporal/ctw.hpp"
#include "align/temporal/global_offset.hpp"
#include "core/camera.hpp"
#include "core/sequence.hpp"

namespace mvalign {

struct OfflineAlignOptions {
  KeypointCleanerOptions clean;
  GlobalTemporalOptions temporal;
  McmcCameraOptions camera;
  CameraStartOptions camera_starts;   // where camera searches start (a ring round the performer)
  CtwOptions ctw = [] {
    CtwOptions c;
    c.step_penalty = 1.0;             // see CtwOptions: holds the warp where motion is slow
    c.ends = {true, true};            // the video may start and end anywhere in the mocap
    return c;
  }();
  // > 0: each CTW round also runs with this CCA regularisation (Zhou's upper end), and its warp is
  // kept where it fits clearly better after the per-frame offsets, within ctw_alternative_ratio
  // of the other's distance (camera_warp_rounds.cpp). A CCA fitted along a wrong first warp
  // learns directions that hold the warp there: another take with a form done once more in the
  // mocap, 90 s, 36.4 px -> 9.7 px (the alternative fitted 30-40% better; 0.3, 0.45 and 0.9 gave
  // the same). At 0.9 one style pair of ten got worse (tests/eval/time_table.py: "happy" 549 ->
  // 719 ms median); taken whenever it fits better (ratio 1) it cost another take's temporal
  // median 40 -> 50 ms and put another style pair 10 s off.
  double ctw_alternative_regularisation = 0.6;
  double ctw_alternative_ratio = 0.9;
  int max_iterations = 5;             // camera + warp rounds (paper: 2-5 to a steady state)
  double converged_warp_frames = 0.25; // stop when the warp moves less than this [video frames]
  int camera_frames = 60;             // video frames, spread over the sequence, for the pose
  double min_detection_confidence = 0.3;
  double band_s = 3.0;                // DTW band half-width around the current warp [s]
  // Local linear fit of each round's warp over +- this [s]: a performer's tempo changes over
  // seconds, while the DTW path wanders inside the cost's valley from frame to frame. 90 s
  // sessions, frames within 2 of the true warp at 0.23 s / 0.75 s: another performer 81 / 85 %,
  // another take 93 / 94 %, simultaneous 99.1 / 100 %; spatial error within 0.2 px.
  double warp_smoothing_s = 0.75;
  double warp_cliff_s = 0.1;          // ... except where the warp leaves the local line by more (rms): a jump, kept sharp [s]
  double mocap_max_gap_s = 0.5;       // mocap gaps up to this are interpolated
  double min_temporal_confidence = 0.05;  // below: the result says it cannot be trusted
  double ambiguous_confidence = 0.5;      // below: the next-best head-height offsets are candidates too
  double coarse_rate_hz = 10;             // camera-free coarse CTW as a candidate start; 0: off
  // Starts whose screening camera fit is within finalist_ratio of the best run every round; the
  // best final fit wins (at most max_finalists of them: each costs a whole alignment).
  double finalist_ratio = 1.25;
  int max_finalists = 2;
  // With rival_screen_ratio > 0, the best start at another place in the mocap
  // (`distinct_place_s` from the best screen's) is a finalist within this looser ratio, ahead of
  // the others: the screen is a short camera search, and on 20 s of a routine done twice the
  // right repetition screened 1.4 x worse than the other and was never run; the final fits of
  // the two places tell them apart (or say they cannot). Off by default (0): on a whole recording
  // of another style the extra finalist's better fit was the wrong warp (Bandai "proud": clip
  // boundaries 5.8 s off against 0.6 s); the live aligner's first alignment turns it on.
  double rival_screen_ratio = 0;
  double distinct_place_s = 2;
  // When the head-height map is ambiguous, its best peak also starts at rate 1 if its fitted
  // rate is within 5% of 1 (0.972 on 20 s of a routine done twice lost it the screen). Off by
  // default (another style's routine read at rate 1 settled 1.7 s off at its clip boundaries);
  // the live aligner's first alignment turns it on.
  bool best_peak_at_rate_1 = false;
  // Finalists whose final fit is within this ratio of the best: the earliest place wins (of a
  // routine done twice, another take fits both repetitions about as well; the earliest is the
  // one that more video cannot refute by running past the end of the mocap). 1: the best fit.
  double earliest_within_ratio = 1;
  FrameOffsetOptions frame_offset;        // step 6
  int offset_camera_rounds = 8;           // camera refits under the per-frame offsets; 0: off
  double refine_window_s = 10;            // step 7: sub-frame warp shift per window [s]; 0: off
  double refine_shift_frames = 1.5;       // largest shift tried [video frames]
  // Step 8. "together": the mocap and the video record one performance; "apart": another take or
  // performer; "auto": decided from the data (the CTW warp on a line of rate ~1 that fits as well).
  std::string pairing = "auto";
  double together_tolerance_frames = 1.5; // warp rows this close to the line lie on it [video frames]
  double together_min_share = 0.8;        // auto: at least this share of the rows must
  double together_max_rate_error = 0.01;  // auto: |line rate - 1| at most this [mocap s per video s]
  double together_max_cost_ratio = 1.03;  // auto: the line's fit after offsets at most this x the warp's
  double together_drift_chi2 = 10.83;     // a clock drift is fitted only where it gains this deviance (chi-square(1), p = 0.001)
  double together_stretch_s = 1.0;        // auto: and on no stretch this long off the line ...
  double together_max_stretch_ratio = 1.15; // ... worse than this x the warp's there
  // Credibility (credibility.cpp): an alignment failing any of these is reported as not credible.
  double credible_max_residual_share = 0.08;  // median residual after offsets / the body's size in the image
  double credible_max_time_contrast = 0.8;    // fit here / fit with the mocap moved elsewhere in time
  double credible_min_camera_inliers = 0.3;   // share of the camera's correspondences within clamp / 4
  // Called at the start of each stage with a short name and the share of the work done (0..1).
  std::function<void(const std::string& stage, double done)> progress;
  Status check() const;
};

struct AlignInput {
  const MocapSequence* mocap = nullptr;       // reference performance, joints [m], Z up
  const KeypointSequence* keypoints = nullptr; // detections in the video
  double video_rate_hz = 0;
  Intrinsics intrinsics;                       // width/height required; fx_px <= 0: focal unknown
  std::optional<Rigid3> initial_cam_from_world;
  // Mocap time [s] of every keypoint row from a sync box (camera and mocap on one clock): the
  // warp is then known. Steps 2 and 4 (and 7) are skipped; the camera is fitted on it.
  const std::vector<double>* known_mocap_time_s = nullptr;
};

struct FrameAlignment {
  std::int64_t video_frame = 0;
  double mocap_time_s = 0;
  Eigen::Vector2d offset_px = Eigen::Vector2d::Zero();
  double scale = 1;                   // per-frame scale about the body (frame_offset.hpp)
  std::array<Eigen::Vector2d, kJointCount> projected_px = zero_per_joint<Eigen::Vector2d>();  // with the offset applied; NaN behind the camera
  std::array<float, kJointCount> residual_px{};             // |detected - projected|, -1 without detection
  std::array<std::uint8_t, kJointCount> flags{};            // JointFlags of the cleaned detection
  std::array<float, kJointCount> confidence{};              // cleaned detection confidence
};

struct IterationLog {
  double warp_change_frames = 0;   // mean change of the warp [video frames]
  double camera_distance_px = 0;   // mean clamped reprojection distance after the camera step
  int ctw_iterations = 0;
};

// Step 8's decision and its line.
struct PairingResult {
  std::string asked = "auto";         // the option ("known" with known timing: no pairing to decide)
  bool together = false;              // what was used
  std::string reason;                 // why (auto), or how well the data agree (together)
  double line_share = 0;              // share of CTW warp rows on the line
  double line_px = 0, warp_px = 0;    // mean clamped distance after offsets under the line, the CTW warp [px]
  LinearTimeMap line;                 // together: mocap time = scale x video time + offset_s
  int rows_before_mocap = 0, rows_after_mocap = 0;  // together: video frames outside the mocap's span
};

// Whether the result can be believed, and which parts.
struct CredibilityPart {
  std::string name;                   // "joints", "time", "camera"
  bool ok = true;
  std::string detail;                 // the figure and its bound
};
struct Credibility {
  bool credible = true;
  std::vector<CredibilityPart> parts;
  double residual_share = 0;          // median residual after offsets over the body's size in the image
  double time_contrast = 0;           // fit under the warp / fit with the mocap moved elsewhere in time
  double camera_inliers = 0;
};

// A starting warp the method tried (paper step 2's offset, its next-best peaks, the coarse CTW
// warp) and where it led: a routine that repeats similar movements fits several places.
struct StartHypothesis {
  std::string name;
  double first_mocap_s = NAN;  // where its final warp (or, not run, its start) puts the first and last video frames [s]
  double last_mocap_s = NAN;
  double screen_px = NAN;      // the screening camera's score (NaN: not screened)
  double final_px = NAN;       // the final camera's score after every round (NaN: not a finalist)
};
// How far apart two hypotheses put the video: the larger gap of its first and last frames [s].
inline double apart_s(const StartHypothesis& a, const StartHypothesis& b) {
  return std::max(std::abs(a.first_mocap_s - b.first_mocap_s), std::abs(a.last_mocap_s - b.last_mocap_s));
}

struct AlignmentRecord {
  std::vector<FrameAlignment> frames;
  CameraPoseEstimate camera;
  LinearTimeMap global;
  CleanedKeypoints cleaned;
  std::vector<IterationLog> history;
  bool converged = false;
  std::string start;                  // which first warp won (head-height offset or coarse CTW)
  std::vector<StartHypothesis> hypotheses;  // every start, the winner first
  PairingResult pairing;
  Credibility credibility;
  std::vector<std::string> warnings;  // anything that lowers trust in the result
};

Result<AlignmentRecord> align_offline(const AlignInput& input, const OfflineAlignOptions& options = {});

}  // namespace mvalign
