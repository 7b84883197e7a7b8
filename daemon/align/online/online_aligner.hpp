// The live method (ARCHITECTURE.md, "How data flows"), fed plain structs as they arrive and returning the
// results it commits. Pure: no sockets, threads or clocks (times come in the messages).
//
//   acquire   once `acquire_s` of video has arrived with mocap beside it, the offline method on
//             what is there gives the first camera and warp (global offset, MCMC, CTW);
//   track     a CTW step at every `step_frames`-th video frame after that (a fixed schedule), on a
//             sliding window from a committed frame (so the warp continues where it was fixed) to
//             the step's frame (an open end); its detections are cleaned with Kalman + RTS, i.e. a
//             fixed-lag smoother;
//   commit    the step ending at frame e makes frames up to e + step_frames - 1 - lag_frames final:
//             each has seen at least lag_frames - step_frames + 1 frames beyond it, and none waits
//             more than lag_frames for its result (the lag is the latency);
//   lock      with live mocap the warp is a line (the same performance): once the window
//             estimates lie on one, frames are committed on it, until the estimates leave it;
//   camera    every `camera_every_s`, a warm-started MCMC on recent committed frames, taking effect
//             `camera_delay_frames` later; a residual far above its running level means the camera
//             moved: relocalise from scratch;
//   lost      committed residuals far above their level after acquisition: acquire again
//             `reacquire_s` later on the video through the loss, in the mocap near the warp in
//             use; if that keeps the warp, `reacquire_again_s` later in all the mocap, on the
//             video since the loss alone and (a reference) on the newest `reacquire_span_s` through it.
// Deterministic in data time: acquisitions, window and camera steps are data (AcquireJob,
// WindowJob, CameraJob) that the caller may solve on worker threads and hand back whenever they
// are done; that changes when results come out, never what they are (unless the caller commits
// frames early: commit_overdue).
// Memory is bounded: live mocap older than `mocap_keep_s` and video rows behind the window go.
// The work is done by parts with one job each (MocapBuffer, CommitLedger, CameraTracker,
// LossMonitor, WindowSchedule, AcquireQueue, LinearWarpLock, SyncClock); this class wires them.
#pragma once

#include <cstdint>
#include <deque>
#include <limits>
#include <optional>
#include <vector>

#include "align/online/linear_warp_lock.hpp"
#include "align/online/loss_monitor.hpp"
#include "align/online/acquire_queue.hpp"
#include "align/online/camera_tracker.hpp"
#include "align/online/commit_ledger.hpp"
#include "align/online/mocap_buffer.hpp"
#include "align/online/online_jobs.hpp"
#include "align/online/sync_clock.hpp"
#include "align/online/window_schedule.hpp"
#include "align/pipeline/offline_aligner.hpp"
#include "core/messages.hpp"
#include "core/sequence.hpp"
#include "core/status.hpp"

namespace mvalign {

struct OnlineAlignOptions {
  // The first alignment, and one after a loss: the offline method, as `mvalign align` runs it
  // (the [offline] settings; its sub-frame refinement over 10 s windows, as offline: over 5 s,
  // another performer 90 s had 94.1 % of frames within 2 of the offline warp against 95.9 %).
  // The offline method as each acquisition runs it, without the CTW rounds' second CCA
  // regularisation: with it, another performer's 90 s session ended with 94.5% of frames within
  // 2 of the offline warp against 96.2% (its reacquisition landed elsewhere), though a form done
  // twice in the video (seed 2) went from 3.36 x offline to 1.34 x. The window steps' own
  // (window_alternative_regularisation) carries the gain on a form done once more in the mocap.
  OfflineAlignOptions acquire = [] {
    OfflineAlignOptions o;
    o.ctw_alternative_regularisation = 0;
    return o;
  }();
  double acquire_s = 20;            // video before the first alignment [s]
  double sync_acquire_s = 5;        // ... with the warp known (a sync box, frame_sync): only the camera to fit [s]
  SyncClockOptions sync;
  // Frame-synchronised recordings without a sync box (one trigger started both, or hardware-
  // synced files): video frame i is at mocap time T0 + frame_sync_offset_s + i / video_rate_hz,
  // T0 the reference performance's first frame; only the camera is fitted, as with a sync box
  // (sync_acquire_s of video, or all there is at the end of input). With a reference only.
  bool frame_sync = false;
  double frame_sync_offset_s = 0;   // [s]
  double min_confidence = 0.3;      // of the global offset; below, wait for more (up to 3 x acquire_s)
  // ... and of the camera correspondences within a quarter of the clamp (inter-subject, 20-45 s
  // of video: 14-31 %, placed seconds wrong; 60 s: 77 %; simultaneous and intra, 20 s: 85-91 %).
  double min_inliers = 0.5;
  // Two starting warps that end as good fits at other places in the mocap (a routine that
  // repeats similar movements fits several): the final fit of the runner-up within this ratio of
  // the best, at least `ambiguous_apart_s` away, and the first alignment waits for more video
  // (up to 3 x acquire_s) rather than commit to one of them.
  double ambiguous_fit_ratio = 1.15;
  double ambiguous_apart_s = 2;
  // A first alignment whose newest 5 s fit this much worse than all of it waits for more video
  // (up to 3 x acquire_s): its warp's open end, where tracking goes on from, stalled or ran
  // ahead (another take, 45 s of video: the last 8 s held 5 s behind, 53 px against 14 px).
  double newest_fit_ratio = 2;
  // The first alignment's finalists: the best start at another place within this ratio of the
  // best screen (offline.rival_screen_ratio), and the best head-height peak at rate 1 too
  // (offline.best_peak_at_rate_1), so that two places are weighed on their final fits. The
  // screen is a short camera search on the start as it is: 20 s of a routine done twice put the
  // right repetition 1.4 x behind the other (hence 1.6), and recorded together (seed 2) its
  // head-height peak 2.3 s off and 2.2 x behind a coarse CTW warp at the other (hence 2.5: run
  // from there, the right one fits 12.6 px against 19.0 on 20 s of video; 1.6: 3.21 x offline).
  // Measured on the fooling sessions and the 90 s intra / inter sessions, not on other styles.
  double acquire_rival_screen_ratio = 2.5;
  double acquire_retry_s = 5;       // how often to try again meanwhile [s of video]
  int lag_frames = 60;              // results trail the newest video frame [video frames]
  // Video that reaches us ahead of its live mocap (the mocap arrives later): a frame's result
  // waits for the mocap of its moment, up to this much video beyond lag_frames; then it goes
  // out on the newest mocap held (a mocap stream that stalled must not stop the results) [s].
  double mocap_wait_s = 5;
  // Until the first alignment, each frame lag_frames old gets a result saying "acquiring" (its
  // detections, nothing projected); its committed result follows the
  // alignment. Clients keep a frame's last result.
  bool announce_acquiring = true;
  double window_s = 10;             // sliding CTW window [s of video]
  int step_frames = 5;              // a CTW step every this many new video frames (5: 1.21 x offline at 30 fps, 10: 1.24 x)
  double band_s = 1.5;              // DTW band around the predicted warp [s]
  // The window's mocap is sampled at the performer's tempo over the last this many seconds of
  // committed warp (the DTW's step penalty then holds that tempo) [s]. Another performer, 90 s:
  // 2 s: 85.5 % of frames within 2 of the offline warp; 10 s: 85.2 %; the video's rate: 83.1 %.
  double tempo_s = 2;
  // CCA + DTW alternations per window step. One: the canonical directions come from the pairing
  // the step starts from (the committed warp and its extrapolation), and the alternation goes on
  // across steps. More let a step re-fit them to its own guess at the uncertain open end, which
  // can confirm itself: at 60 fps, 2 or 3 alternations per step made the warp stall behind the
  // truth and never recover (90 s session: 44 px against 4.5 px with one).
  int window_ctw_iterations = 1;
  // > 0: against a reference performance (recorded apart), each window step also tries this CCA
  // regularisation, its warp kept where it fits within acquire.ctw_alternative_ratio of the
  // other's, as the offline rounds do (a form done once more in the mocap: 17.3 -> 11.4 px).
  // Not with live mocap of the performance in the video: on the hour at 20 x it brought 6 rises
  // of the residuals and a reacquisition instead of 2 rises and the warp lock, and ended 9.2 s
  // behind instead of 1.0 s.
  double window_alternative_regularisation = 0.6;
  // Each window's detections have the left/right labels of each arm and leg that fit the mocap
  // projected at the predicted warp (limb_labels.hpp): the mirrored labels are taken where they
  // fit below this share of the given ones (0: off).
  double limb_swap_ratio = 0.5;
  // Each window's frames not yet committed are also tried on straight lines from the last
  // committed frame at tempos [1 / this, this] x the window's, and the line that fits them best
  // (the joints after the frame's offset, clamped) replaces the CTW warp there where it fits them
  // better and departs from it by open_end_apart_s somewhere (window_step.cpp: where a detector's
  // errors hide the moment from CTW's canonical space) (<= 1: off). The rendered 5-minute session
  // with MediaPipe's keypoints: 38.6 px, 68% of frames over 0.5 s off without; 13.5 px, 12% with.
  // open_end_apart_s: where CTW is right a line near it may fit as well and times coarser: with
  // 0.1 s another performer's 90 s had 91.0% of frames within 2 of the offline warp, with every
  // line 91.8%, with 0.2 s 95.4% (96.3% without lines).
  double open_end_tempo_ratio = 2;
  double open_end_apart_s = 0.2;
  // Live mocap of the performance in the video: once the window steps' estimates lie on a line
  // (linear_warp_lock.hpp), frames are committed on it. Not with a reference performance or a
  // sync box (its line is known).
  LinearWarpLockOptions lock;
  double lock_evidence_back_s = 3;  // a window's estimate this far behind its end is the lock's evidence (well inside the window) [s]
  double window_smoothing_s = 0.23; // each window's path: local line over +- this [s] (0.75 s, the offline's, before the commit smoothing: another take 95.4 % against 97.5 % within 2 frames)
  // Frames are committed (their warp final: later windows start from it) commit_smoothing_s
  // before their results go out, and a frame's result takes a line fitted to the committed warp
  // over +- commit_smoothing_s around it (smoothed_warp_at; at most half of lag_frames goes to
  // this). Each frame's estimate comes from another window step and wanders in the DTW cost's
  // valley; the line does not (the offline warp is smoothed as much, acquire.warp_smoothing_s).
  // Another performer, 90 s: 85.5 % of frames within 2 of the offline warp -> 94.1 % [s].
  double commit_smoothing_s = 0.75;
  double refine_s = 5;              // sub-frame refinement of each window over its last this many seconds; 0: off
  bool external_steps = false;      // true: the caller runs window and camera steps (prepare, solve, apply)
  double camera_every_s = 5;        // camera refresh period [s of video]
  int camera_delay_frames = 30;     // a refresh takes effect this many video frames after it starts
  double camera_history_s = 30;     // committed frames a refresh fits [s]
  // The camera is judged on the newest committed frames alone (over camera_history_s a moved
  // camera's frames were outweighed, and refreshes fitted a blend: 20 degrees round the
  // performer, 8.7 px after the move against 3.9 before, never relocalised); a relocalisation
  // fits them alone, and later refreshes reach no further back [s].
  double relocalise_history_s = 10;
  double relocalise_ratio = 2.5;    // residual over its running level that means a moved camera
  double lost_ratio = 3.0;          // committed residuals (median over joints) this far above their level after acquisition: lost, acquire again
  double lost_floor_px = 15;        // ... and above this [px]
  // A loss is aligned afresh `reacquire_s` of video after it, on that video and up to
  // `reacquire_before_s` before it (the new alignment sees 20 s, as the first one, yet the wrong
  // warp goes out for 6 s rather than 20: a warp running at the wrong tempo), against the mocap
  // within `reacquire_reach_s` of where the warp in use put that video. If that first look keeps
  // the warp in use, a second one aligns the video since the loss alone, `reacquire_again_s`
  // after it, against all the mocap (a cut in the video: no warp through the loss follows it),
  // and also the newest `reacquire_span_s` of video through the loss (a routine repeated whole
  // fits each repetition, the more so for another performer, until the video outlasts one), and
  // takes the one that fits the video since the loss better. With live mocap, the second look
  // alone, on the video since the loss [s].
  double reacquire_s = 6;
  double reacquire_before_s = 14;
  double reacquire_reach_s = 30;
  double reacquire_again_s = 20;
  double reacquire_span_s = 60;
  // A reacquired warp within this (median over the committed frames it covers) of the warp in
  // use confirms it: the warp stands (inter-subject sessions: residuals rise where the other
  // performer's pose differs, the warp right) [s].
  double reacquire_agree_s = 0.1;
  double reacquire_better = 0.8;    // ... else its fit (median over frames of the clamped offset fit) must be below this share of the warp in use's
  double mocap_keep_s = 120;        // live mocap kept [s]
  int max_video_gap_frames = 60;    // a longer gap in frame numbers restarts acquisition
  double video_rate_hz = 30;
  Intrinsics intrinsics;            // width/height required; fx_px <= 0: focal unknown
  Status check() const;
};

enum class OnlineState { kAcquiring, kTracking, kRelocalising };

class OnlineAligner {
 public:
  explicit OnlineAligner(const OnlineAlignOptions& options);

  // A fixed reference performance (inter-subject sessions); live mocap frames are then ignored.
  void set_reference(MocapSequence reference);
  // `arrival_t_ns` on `arrival_clock`: when the frame reached us (its message's stamp), which
  // tells the sync box's counter of it when the box's edges are on the same clock.
  void feed_mocap(const MocapFrame& frame, std::int64_t arrival_t_ns = 0, ClockSource arrival_clock = ClockSource::kUnknown);
  // A sync box's edge: once camera and mocap frames are both on its clock the warp is known
  // (simultaneous sessions; ignored with a reference performance).
  void feed_sync(const SyncEvent& event);
  bool synced() const { return !mocap_.fixed() && sync_.ready(); }
  // The warp is given (a sync box, or frame_sync against a reference): only the camera is fitted.
  bool timing_known() const { return synced() || frame_synced(); }
  bool frame_synced() const { return options_.frame_sync && mocap_.fixed(); }
  // frame_sync: video frames since the stream began whose mocap time lies outside the reference
  // (a video longer than the mocap, or a wrong offset); their results project its nearest end.
  std::int64_t frames_outside_reference() const;
  const SyncClock& sync_clock() const { return sync_; }
  // The warp follows a line fitted to the window steps' estimates (live mocap only).
  bool warp_locked() const { return lock_.locked(); }
  const LinearWarpLock& warp_lock() const { return lock_; }
  // The main person of a keypoint frame; returns the results this frame lets us commit.
  std::vector<AlignmentResult> feed_keypoints(const KeypointFrame& frame);
  std::vector<AlignmentResult> flush();  // end of input: commit what is left
  void reset();

  // Steps run by the caller (options.external_steps), e.g. each kind on a worker thread: prepare
  // when it says so (nullopt: nothing due, or waiting for another step), solve anywhere, apply here.
  std::optional<WindowJob> prepare_window();
  static WindowSolution solve_window(const WindowJob& job);
  std::vector<AlignmentResult> apply_window(WindowSolution solution);  // returns what it commits
  std::optional<AcquireJob> prepare_acquire();
  static AcquireSolution solve_acquire(const AcquireJob& job);
  std::vector<AlignmentResult> apply_acquire(AcquireSolution solution);  // returns what it commits
  std::optional<CameraJob> prepare_camera();
  static CameraSolution solve_camera(const CameraJob& job);
  void apply_camera(CameraSolution solution);  // held until it takes effect
  // Frames up to `last` (and lag_frames behind the newest) go out now, on the warp as it stands:
  // for a caller whose worker is late past its deadline.
  std::vector<AlignmentResult> commit_overdue(std::int64_t last);
  std::int64_t newest_frame() const { return ledger_.first() + video_.frame_count() - 1; }

  OnlineState state() const { return state_ == OnlineState::kTracking && camera_.relocalising() ? OnlineState::kRelocalising : state_; }
  double temporal_confidence() const { return confidence_; }
  const std::optional<CameraPoseEstimate>& camera() const { return camera_.camera(); }
  int lag_frames() const { return options_.lag_frames; }
  int relocalisations() const { return camera_.relocalisations(); }
  int reacquisitions() const { return reacquisitions_; }  // a new warp after a loss
  int confirmed_losses() const { return confirmed_losses_; }  // a loss after which the warp stood
  // The latest (re)acquisition's choice between its starting warps, or why it waits; empty: none yet.
  const std::string& acquisition_choice() const { return acquisition_choice_; }
  std::int64_t committed_until() const { return ledger_.committed_until(); }  // next frame to commit
  std::size_t mocap_frames() const { return static_cast<std::size_t>(mocap().frame_count); }
  std::size_t video_rows() const { return static_cast<std::size_t>(video_.frame_count()); }

 private:
  void schedule_acquire();   // an attempt is due at the newest frame: its job, from the state now
  AcquireJob acquire_job(std::int64_t at, std::int64_t first, KeypointSequence video, MocapSequence mocap, bool again,
                         bool accept_any, bool first_look = false) const;
  AcquireJob first_acquire_job(bool accept_any) const;  // on everything held now
  bool acquire_now();        // end of input: on whatever there is, at once
  std::vector<AlignmentResult> run_acquisitions_inline();  // every job queued, in order
  std::vector<AlignmentResult> run_steps_inline();
  std::vector<AlignmentResult> announce_acquiring();  // "acquiring" results of the frames now lag_frames old
  AlignmentResult acquiring_result(int row) const;
  void maybe_reacquire();    // schedules the reacquisition once its frame has come
  MocapSequence reacquire_mocap(std::int64_t from_frame, std::int64_t at, bool within_reach) const;
  bool install_acquisition(const AcquireJob& job, AlignmentRecord record);  // false: a reacquisition kept the warp in use
  // A reacquisition agrees with the committed warp, or does not fit its video clearly better.
  bool keeps_warp(const AcquireJob& job, const AlignmentRecord& record) const;
  std::int64_t next_step() const { return windows_.next(); }
  bool window_blocked() const;      // by a camera refresh about to take effect, or a reacquisition
  std::int64_t reacquire_at() const;  // the frame a pending reacquisition aligns up to (loss_ says lost)
  // A loss gets a first look against a reference performance; with live mocap (one performance:
  // the lock holds its line and tempo) the second look alone, as a first look's new warps broke
  // the lock again and again over an hour of the routine at 20 x.
  bool first_look_due() const { return mocap_.fixed() && !second_look_; }
  // A second look against a reference also aligns the newest reacquire_span_s through the loss
  // (with live mocap, the only look: the lock holds the tempo, and an hour at 20 x fell 10 s
  // behind with the span's solves).
  bool spans_loss(bool first_look) const { return !first_look && mocap_.fixed() && options_.reacquire_span_s > 0; }
  // Mocap time [s] of video frames [first, first + count) by the sync box or frame_sync; empty
  // when the timing is not known.
  std::vector<double> known_mocap_time_s(std::int64_t first, int count) const;
  void maybe_schedule_camera(std::int64_t step_frame);  // at a window step: a refresh, if one is due
  bool lock_applies() const { return options_.lock.enabled && !mocap_.fixed() && !synced(); }
  void update_lock(const WindowSolution& w, std::int64_t last);  // a window step's evidence; frames up to `last` are to be committed
  void finish_in_flight();          // at the end of input
  std::optional<WindowJob> window_job(std::int64_t end);
  void start_epoch();               // in-flight steps belong to the old state
  // Commits frames up to `last_index` and publishes the ones whose smoothing span is committed.
  // Commits up to last_index with the mocap held when frame mocap_at arrived (kAllHeld: all of
  // it, at the end), but no frame whose mocap has not arrived (see mocap_wait_s).
  std::vector<AlignmentResult> commit_until(std::int64_t last_index, std::int64_t mocap_at);
  static constexpr std::int64_t kAllHeld = std::numeric_limits<std::int64_t>::max();
  int mocap_held_at(std::int64_t mocap_at) const;
  std::int64_t mocap_ready_until(std::int64_t last_index, int mocap_held) const;
  std::vector<AlignmentResult> commit_burst(std::int64_t last_index, std::int64_t mocap_at);  // after an acquisition
  AlignmentResult result_for(int row, double mocap_time_s, int mocap_limit) const;
  // Committed frames whose smoothing span is committed (all: every one, at the end of input or
  // before a restart) go out, projecting the mocap that had arrived with frame `mocap_at`.
  std::vector<AlignmentResult> publish(std::int64_t mocap_at, bool all);
  int commit_lag() const { return ledger_.commit_lag(); }  // [video frames]
  double window_tempo(std::int64_t anchor, int n) const;  // the performer's recent tempo [mocap s per video s]
  int arrived_mocap(std::int64_t index) const;  // live mocap frames held when frame `index` arrived
  int row_of(std::int64_t index) const { return static_cast<int>(index - ledger_.first()); }
  double mocap_frame_of(double mocap_time_s) const { return mocap_.frame_of(mocap_time_s); }
  const MocapSequence& mocap() const { return mocap_.sequence(); }
  void trim();

  OnlineAlignOptions options_;
  MocapBuffer mocap_;               // live mocap (bounded) or the reference
  KeypointSequence video_;          // raw detections, one row per frame index from ledger_.first()
  CleanedKeypoints cleaned_;        // of the last window, rows from cleaned_first_
  std::int64_t cleaned_first_ = 0;
  std::deque<std::int64_t> mocap_end_;  // per video row: the live mocap frame number it arrived after
  std::int64_t announced_until_ = 0;  // next frame to get an "acquiring" result
  std::uint64_t epoch_ = 0;
  WindowSchedule windows_;                        // when window steps run; one in flight at most
  AcquireQueue acquisitions_;                     // scheduled, in order, until applied
  CameraTracker camera_;
  int reacquisitions_ = 0, confirmed_losses_ = 0;
  std::string acquisition_choice_;
  bool second_look_ = false;  // the loss being handled had its first look, which kept the warp
  std::int64_t stream_first_ = 0;  // the first video frame since the start (or a restart) of the stream
  LossMonitor loss_;                       // the published frames' residuals: is the warp lost?
  CommitLedger ledger_;                    // the warp per video frame; committed and published frames
  double confidence_ = 0;
  SyncClock sync_;
  LinearWarpLock lock_;
  OnlineState state_ = OnlineState::kAcquiring;
};

}  // namespace mvalign
