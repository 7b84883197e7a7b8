// Whether the warp has lost its way (a repeated movement taken for the next one, a cut in the
// video): such a warp does not come back by itself, but the committed frames' residuals say so.
// Their median over the newest 5 s is held to its level soon after (re)acquisition; far above
// it, the warp is lost from where the median crossed.
#pragma once

#include <cstdint>
#include <deque>
#include <optional>

namespace mvalign {

struct LossOptions {
  double lost_ratio = 3.0;      // the level's multiple that means lost
  double lost_floor_px = 15;    // ... and never below this [px]
  double video_rate_hz = 30;    // the window is 5 s of video
};

class LossMonitor {
 public:
  explicit LossMonitor(const LossOptions& options) : options_(options) {}

  // Frame `frame`'s median joint residual [px] (< 0: it has none), frames in order.
  void watch(double residual_px, std::int64_t frame);
  // The first frame of the residuals that said the warp is lost.
  const std::optional<std::int64_t>& lost_since() const { return lost_since_; }
  // After an acquisition: its own frames say nothing of being lost later, and the level is that
  // of the first good stretch after it, so that a poor acquisition is noticed too.
  void restart();
  // The warp stood after all (a reacquisition confirmed it): the level is taken afresh.
  void relevel() { level_px_ = 0; }
  void forget_loss() { lost_since_.reset(); }  // too late to act on it (the end of input)
  void mark_lost(std::int64_t since) { lost_since_ = since; }  // still lost: a look at it kept the warp
  void reset();

 private:
  LossOptions options_;
  std::deque<double> recent_px_;          // of the latest frames
  double level_px_ = 0;                   // their median soon after (re)acquisition; 0: not yet
  std::optional<std::int64_t> lost_since_;
};

}  // namespace mvalign
