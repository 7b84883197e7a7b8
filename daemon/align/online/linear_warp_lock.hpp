// The warp of a live mocap stream against the video of the same performance is a line: both
// record one movement at one time, so mocap time = offset + rate x video time, the rate being 1
// up to the clocks' drift. The window steps' DTW estimates it frame by frame to within a frame or
// two (slow stretches leave its valley flat); a robust line through a minute of those estimates
// is steadier by an order of magnitude. The lock holds while the line fits: it engages once
// `min_span_s` of evidence lies on a line of rate near 1, and breaks when the newest DTW
// estimates leave it (the performer in the video is not the mocap's, a counter jumped). A jump
// beyond the DTW's band about the line does not show in its estimates: the online aligner's
// residual test says "lost" then, and the reacquisition that follows clears the lock.
// Pure: fed warp estimates, asked for the line.
#pragma once

#include <cstdint>
#include <deque>
#include <utility>

#include "core/status.hpp"

namespace mvalign {

struct LinearWarpLockOptions {
  bool enabled = true;
  double fit_s = 60;               // evidence kept for the fit [s of video]
  double min_span_s = 15;          // evidence, first to last, before it locks [s]
  double max_residual_s = 0.03;    // robust sd of the evidence about the line, to lock [s]
  double max_rate_error = 0.01;    // |rate - 1| to lock [mocap s per video s]
  double min_inlier_share = 0.8;   // of the evidence within max(3 sd, outlier_s) of the line, to lock
  double outlier_s = 0.067;        // evidence this close to the line is never an outlier [s] (slow stretches: the DTW strays a frame or two)
  double unlock_s = 0.25;          // median departure of the newest DTW estimates that breaks the lock [s]
  double unlock_window_s = 2;      // ... over this much video [s]
  double video_rate_hz = 30;       // the online aligner sets its own
  Status check() const;
};

class LinearWarpLock {
 public:
  explicit LinearWarpLock(const LinearWarpLockOptions& options = {}) : options_(options) {}

  // A well-determined estimate of frame `index`'s mocap time (frames in increasing order); then
  // refit() once for the batch.
  void add_evidence(std::int64_t index, double mocap_time_s);
  void refit();
  // The estimate the DTW would commit for `index`: a run of them off the line breaks the lock
  // (and drops the evidence: what follows is another line, or none).
  void check_departure(std::int64_t index, double mocap_time_s);
  void clear();

  bool locked() const { return locked_; }
  double at(std::int64_t index) const { return t0_ + rate_ * static_cast<double>(index - i0_) / options_.video_rate_hz; }
  double rate() const { return rate_; }             // mocap s per video s
  double residual_s() const { return residual_s_; } // robust sd of the evidence about the line
  int breaks() const { return breaks_; }            // locks broken so far

 private:
  LinearWarpLockOptions options_;
  std::deque<std::pair<std::int64_t, double>> evidence_;  // video frame, mocap time [s]
  std::deque<double> departures_s_;                       // newest DTW estimates minus the line
  bool locked_ = false;
  std::int64_t i0_ = 0;   // line: t = t0 + rate (index - i0) / video rate
  double t0_ = 0, rate_ = 1, residual_s_ = 0;
  int breaks_ = 0;
};

}  // namespace mvalign
