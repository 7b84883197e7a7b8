// The online aligner's steps as data (online_aligner.hpp): each is prepared from the aligner's
// state at a fixed frame, solved anywhere (a worker thread: a job reads nothing else) and
// applied back; a job carries the epoch of the state it belongs to, so a stale answer is dropped.
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include "align/pipeline/offline_aligner.hpp"
#include "core/sequence.hpp"

namespace mvalign {

// One sliding-window CTW step, as data: prepared from the aligner's state, solved anywhere (a
// worker thread: it reads nothing else), applied back.
struct WindowJob {
  std::uint64_t epoch = 0;          // of the aligner's state it belongs to
  std::int64_t anchor = 0;          // video frame of row 0 (its warp is final or known)
  std::int64_t end = 0;             // video frame of the last row: the step's place in the schedule
  double f0 = 0, per_video = 1;     // mocap frame of Y row 0, mocap frames per video frame
  double mocap_start_s = 0, mocap_rate_hz = 100;
  KeypointSequence rows;            // raw detections of the window
  RowMatrixXd Y;                    // projected mocap along the window
  std::vector<std::uint8_t> y_ok;   // per Y row and joint: projected (else Y holds the image centre)
  RowMatrixXd fallback;             // projected mocap at the predicted warp, for undetected joints
  std::vector<double> predicted;    // predicted warp [Y rows]
  int final_rows = 0;               // rows from 0 whose warp is final (committed)
  bool known = false;               // the prediction is the sync box's or frame_sync's: no CTW, only the cleaning
  KeypointCleanerOptions clean;
  CtwOptions ctw;
  double alternative_regularisation = 0, alternative_ratio = 1;  // OfflineAlignOptions::ctw_alternative_*
  int smoothing_frames = 7;
  double cliff_rows = 3;            // smooth_warp's jump threshold [Y rows]
  // Sub-frame refinement over the last refine_rows rows (subframe_shift.hpp): shifts up to
  // refine_shift_frames [video frames], joints with confidence >= min_detection_confidence, clamp [px].
  int refine_rows = 0;
  double refine_shift_frames = 1.5, min_detection_confidence = 0.3, clamp_px = 100;
  // > 0: the rows' left/right limb labels matched to `fallback` first (limb_labels.hpp).
  double limb_swap_ratio = 0;
  // > 1: the rows not yet committed are also tried on lines (straighten_open_end), taken where
  // they fit better and depart from the CTW warp by open_end_apart_rows [Y rows] somewhere.
  double open_end_tempo_ratio = 2, open_end_apart_rows = 6;
};
struct WindowSolution {
  std::uint64_t epoch = 0;
  std::int64_t anchor = 0, end = 0;
  std::vector<double> mocap_time_s; // per window row
  CleanedKeypoints cleaned;
  bool ok = false;
};

// One acquisition (the first, a retry while the offset is not yet confident, or again after a
// loss), as data: the offline method on what had arrived at its scheduled frame.
struct AcquireJob {
  std::uint64_t epoch = 0;
  std::int64_t at = 0;              // the newest video frame when it was scheduled
  std::int64_t first = 0;           // video frame of row 0 of `video`
  bool again = false;               // after a loss: replaces the warp of the frames not yet committed
  std::int64_t lost_since = 0;      // again: the first frame the loss was seen in (the warp in use is judged from there)
  bool first_look = false;          // again: the quick look (video through the loss, mocap within reach)
  int tail_row = 0;                 // > 0, a second look: the video from this row on (since the loss) is also aligned alone
  bool accept_any = false;          // take the result whatever its offset's confidence
  MocapSequence mocap;              // the live mocap as it had arrived, or the reference
  KeypointSequence video;
  double video_rate_hz = 30;
  Intrinsics intrinsics;
  std::optional<Rigid3> start;      // camera pose to start from
  std::vector<double> known_mocap_time_s;  // per video row, from the sync box or frame_sync; empty: none
  OfflineAlignOptions align;
  double min_confidence = 0, min_inliers = 0;
  double ambiguous_fit_ratio = 0, ambiguous_apart_s = 0;
  double newest_fit_ratio = 0;      // a first alignment waits where its newest 5 s fit this much worse than all of it
};
struct AcquireSolution {
  std::uint64_t epoch = 0;
  std::int64_t at = 0;
  std::optional<AlignmentRecord> record;  // none: it failed, or is not confident enough yet
  int first_row = 0;                      // the job's video row of the record's first frame (the tail alone won)
  std::string choice;                     // which starting warps it weighed, and what it chose or why it waits
};

// One camera refresh (or, after a moved camera, relocalisation), as data.
struct CameraJob {
  std::uint64_t epoch = 0;
  std::vector<Correspondence> correspondences;  // committed frames: mocap joints and detections
  Intrinsics intrinsics;
  std::vector<Rigid3> starts;
  McmcCameraOptions mcmc;
  bool relocalise = false;
  std::int64_t from = 0;            // first frame of the correspondences
  double current_px = 0;            // a refresh: their mean clamped distance under the camera in use
  double recent_px = 0;             // ... over the newest frames (relocalise_history_s) alone
};
struct CameraSolution {
  std::uint64_t epoch = 0;
  std::optional<CameraPoseEstimate> estimate;
  bool relocalise = false;
  std::int64_t from = 0;
  double current_px = 0, recent_px = 0;
};

}  // namespace mvalign
