// The stages of the offline method (offline_aligner.hpp), each a function that takes what it
// uses and returns what it finds, so that each can be tested and reused (the live acquisition
// runs them through align_offline; its reacquisition check uses frame_joints.hpp).
//
//   check_align_input     refuse inputs the method cannot work on, saying why
//   make_align_context    clean the keypoints, fill mocap gaps, settle the intrinsics
//   start_candidates      first warps: head-height map, its next-best peaks, coarse CTW
//   screen_starts         a short camera search on each; the close ones go on
//   run_rounds            camera and warp alternately until the warp settles (steps 3-5)
//   refit_under_offsets   per-frame offsets, the camera refitted under them (step 6)
//   refine_subframe       sub-frame shifts of the warp in windows (step 7)
//   check_pairing         recorded together? the CTW warp against a robust line (step 8)
//   refine_line           the line's offset and drift sub-frame (step 8)
//   assess_credibility    can it be believed? joints, time, camera
//   assemble_frames       the per-frame output
//
// A warp here is the mocap frame (fractional) of every keypoint row.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "align/pipeline/frame_joints.hpp"
#include "align/pipeline/offline_aligner.hpp"
#include "align/spatial/frame_offset.hpp"
#include "align/temporal/robust_line.hpp"

namespace mvalign {

using Warp = std::vector<double>;  // mocap frame per keypoint row

// What every stage reads: the inputs after cleaning, and the options in force.
struct AlignContext {
  const OfflineAlignOptions* options = nullptr;
  MocapSequence mocap;              // short gaps filled
  CleanedKeypoints cleaned;         // the detections after Kalman + RTS
  double video_rate_hz = 30;
  Intrinsics intrinsics;            // a normal lens guessed when the focal length is unknown
  McmcCameraOptions camera;         // estimate_focal set when it is unknown
  bool focal_guessed = false;       // no focal length was given
  double head_height_m = 0;         // the mocap's mean head height (where camera starts stand)
  std::optional<Rigid3> initial_cam_from_world;
  bool known_warp = false;          // a sync box's timestamps: only the camera is fitted

  const KeypointSequence& keypoints() const { return cleaned.keypoints; }
  int rows() const { return cleaned.keypoints.frame_count(); }
  double video_time_s(int row) const;
  const KeypointSequence* raw = nullptr;  // the detections as given
  FrameDetections detections(int row) const;  // usable: confident and measured
  // The detector's own positions of the joints the cleaner accepted (its left/right swaps undone):
  // for sub-frame timing, where the smoother's lag behind fast motion would show.
  FrameDetections measured(int row) const;
  void progress(const std::string& stage, double done) const;
};

Status check_align_input(const AlignInput& input);
Result<AlignContext> make_align_context(const AlignInput& input, const OfflineAlignOptions& options);

// The warp of a linear time map: mocap time = scale * video time + offset_s.
Warp linear_warp(const AlignContext& c, double scale, double offset_s);
// A known warp (a sync box's mocap time of every row [s]) in mocap frames.
Warp known_warp(const AlignContext& c, const std::vector<double>& mocap_time_s);
// The linear map a known warp follows (least squares), with full confidence.
LinearTimeMap fit_time_map(const AlignContext& c, const std::vector<double>& mocap_time_s);
// Video rows the warp sends outside the mocap.
int frames_outside(const AlignContext& c, const Warp& warp);
// "120-300, 900-950": the video frame numbers of the runs of rows with marked[row], at most
// `max_runs` of them ("and 3 more").
std::string frame_ranges(const AlignContext& c, const std::vector<char>& marked, int max_runs = 5);
// A camera fit's mean clamped distance, with rows outside the mocap counted at the clamp, so
// that a start cannot win by fitting a few frames well [px].
double start_score(const AlignContext& c, const Warp& warp, double mean_distance_px);
// Correspondences on camera_frames rows spread over the video; with `offsets`, each detection
// moves by minus its frame's offset (the camera under per-frame offsets).
std::vector<Correspondence> camera_correspondences(const AlignContext& c, const Warp& warp,
                                                   const std::vector<FrameCorrection>* offsets = nullptr);

// A camera-free first warp: CTW between body-centred mocap joints (3D) and torso-normalised
// detections (2D) at options.coarse_rate_hz; it follows another performer's tempo. Nothing when
// the data do not allow it.
std::optional<Warp> coarse_warp(const AlignContext& c);

struct StartCandidate {
  std::string name;                 // for the report: which start won
  Warp warp;
  std::optional<Rigid3> pose;       // the screen's camera (or the given one)
  double screen = 0;                // start_score of the screen's camera
};
// The head-height map (or the known warp) first, its next-best peaks when it is ambiguous, the
// coarse CTW warp.
std::vector<StartCandidate> start_candidates(const AlignContext& c, const LinearTimeMap& global, const Warp& first);
// Indices of the candidates worth every round, best screen first: the best start at another
// place within rival_screen_ratio of the best, then others within finalist_ratio, at most
// max_finalists. With one candidate, no screening.
std::vector<std::size_t> screen_starts(const AlignContext& c, std::vector<StartCandidate>* candidates);

struct Rounds {
  CameraPoseEstimate camera;
  Warp warp;
  std::vector<IterationLog> history;
  bool converged = false;
  double score = 0;                 // start_score of the final camera
};
// Steps 3-5 from `warp`: camera and warp alternately until the warp moves less than
// converged_warp_frames, then the final camera on the final warp.
Result<Rounds> run_rounds(const AlignContext& c, Warp warp, std::optional<Rigid3> pose);

// One CTW round (step 4) under `camera`: the next warp, smoothed, and the CTW's iterations.
struct WarpRound {
  Warp warp;
  int ctw_iterations = 0;
  double change_frames = 0;         // mean |change| [video frames]
};
Result<WarpRound> warp_round(const AlignContext& c, const CameraCalibration& camera, const Warp& warp);

// Every frame's projections and detections under a camera, and its offset (step 6).
struct FramePairing {
  std::vector<Projected> projected;
  std::vector<FramePairs> pairs;
  std::vector<FrameCorrection> corrections;
};
FramePairing pair_frames(const AlignContext& c, const CameraCalibration& camera, const Warp& warp);
// Mean clamped distance after the per-frame corrections: what the output will show [px].
double corrected_distance(const FramePairing& p, double clamp_px);
// The same per row: the sum of the clamped distances, and how many joints (step 8 compares stretches).
void row_distances(const FramePairing& p, double clamp_px, std::vector<double>* sum, std::vector<int>* count);
// The video performer may stand elsewhere than the mocap performer did (another take, person):
// the camera refitted under the per-frame offsets while the output fits clearly better.
CameraPoseEstimate refit_under_offsets(const AlignContext& c, const Warp& warp, CameraPoseEstimate camera);

// Step 7: in windows of refine_window_s, the shift of up to refine_shift_frames that fits best,
// interpolated between window centres.
Warp refine_subframe(const AlignContext& c, const CameraCalibration& camera, Warp warp);
// The shifts step 7 finds: per window of refine_window_s (half overlapping), its centre row and
// the shift of the warp that fits best there [mocap frames]; windows with no row inside the
// mocap are left out.
struct WindowShift {
  double centre_row = 0;
  double shift_frames = 0;
};
std::vector<WindowShift> window_shifts(const AlignContext& c, const CameraCalibration& camera, const Warp& warp);

// Step 8. A line warp: mocap frame = a + b x video time [s] (robust_line.hpp), unclamped: video
// frames before or after the mocap get times outside it.
Warp line_warp(const AlignContext& c, const RobustLine& line);
struct PairingCheck {
  RobustLine line;                  // through the warp
  double share = 0;                 // rows within together_tolerance_frames of it
  double rate = 1;                  // mocap s per video s
  double line_px = 0, warp_px = 0;  // corrected_distance under the line, under the warp
  bool together = false;            // what auto decides
  std::string reason;
  std::string off_line;             // the video frames the warp leaves the line by more (ranges)
};
PairingCheck check_pairing(const AlignContext& c, const CameraCalibration& camera, const Warp& warp);
// The line moved to where the joints fit best: window shifts about it, a robust line through them.
RobustLine refine_line(const AlignContext& c, const CameraCalibration& camera, const RobustLine& line);

// Whether the alignment can be believed: joints, time and camera (credibility.cpp).
Credibility assess_credibility(const AlignContext& c, const CameraPoseEstimate& camera, const Warp& warp, const FramePairing& pairing);

std::vector<FrameAlignment> assemble_frames(const AlignContext& c, const Warp& warp, const FramePairing& pairing);

}  // namespace mvalign
