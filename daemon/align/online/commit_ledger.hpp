// The live warp, frame by frame: each video frame's mocap time as the window steps estimate it,
// which frames are committed (their warp final: later windows start from it) and which have gone
// out. A frame's result takes a line fitted to the committed warp over +- smoothing_s around it,
// so it goes out smoothing_s after its commit, all within lag_frames of the newest frame.
#pragma once

#include <cstdint>
#include <deque>
#include <algorithm>
#include <functional>

#include "align/online/linear_warp_lock.hpp"

namespace mvalign {

struct CommitOptions {
  int lag_frames = 60;              // results trail the newest video frame [video frames]
  double smoothing_s = 0.75;        // a result's line spans +- this (at most half the lag) [s]
  double cliff_s = 0.1;             // ... the side that follows a jump where the line misses it by more (rms) [s]
  double video_rate_hz = 30;
};

class CommitLedger {
 public:
  explicit CommitLedger(const CommitOptions& options) : options_(options) {}

  void start(std::int64_t frame);   // the first video frame: every cursor there
  void reset();
  void add_row();                   // the next video frame, its warp not yet estimated

  std::int64_t first() const { return first_; }
  std::int64_t end() const { return first_ + static_cast<std::int64_t>(warp_s_.size()); }  // one past the newest
  bool holds(std::int64_t frame) const { return frame >= first_ && frame < end(); }
  double warp_s(std::int64_t frame) const { return warp_s_[row(frame)]; }  // NaN where not yet estimated [s]
  void set_warp_s(std::int64_t frame, double mocap_time_s) { warp_s_[row(frame)] = mocap_time_s; }

  std::int64_t committed_until() const { return committed_until_; }  // the next frame to commit
  std::int64_t published_until() const { return published_until_; }  // the next committed frame to go out
  // First frame of the warp as it now runs (acquisition, or the last reacquisition): windows,
  // slopes and camera refreshes look no further back, as frames committed before a reacquisition
  // are final but belong to the warp that was lost.
  std::int64_t warp_from() const { return warp_from_; }
  std::int64_t current_from() const { return std::max(first_, warp_from_); }
  void start_warp_at_next_commit() { warp_from_ = committed_until_; }

  int smoothing_half() const;       // [video frames]
  int commit_lag() const { return options_.lag_frames - smoothing_half(); }  // [video frames]

  // Commits frames up to `last`: one not estimated takes the lock's line if locked, else the
  // frame before's warp plus a frame (or `fallback_s`); never back in time within a warp.
  void commit_until(std::int64_t last, const LinearWarpLock& lock, double fallback_s);
  // Committed frames whose smoothing span is committed (all: every committed one, at the end of
  // input or before a restart) go out, in order: emit(frame, its mocap time [s]).
  void publish(bool all, const std::function<void(std::int64_t frame, double mocap_time_s)>& emit);
  void drop_front(std::int64_t rows);  // memory: rows no window or refresh needs

 private:
  std::size_t row(std::int64_t frame) const { return static_cast<std::size_t>(frame - first_); }
  double smoothed_warp_s(std::int64_t frame) const;

  CommitOptions options_;
  std::int64_t first_ = 0;          // frame of row 0
  std::deque<double> warp_s_;       // mocap time per row [s]
  std::int64_t committed_until_ = 0, published_until_ = 0, warp_from_ = 0;
  double last_published_s_ = 0;     // the mocap time of the frame that went out last [s]
};

}  // namespace mvalign
