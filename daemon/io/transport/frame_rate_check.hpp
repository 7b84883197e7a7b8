// Whether a video stream runs at the rate the aligner was configured for. The aligner reads
// frame numbers as time at camera.video_rate_hz; a 25 fps camera read as 30 fps puts every
// warp 20% off in tempo and the alignment fails without a word. The check measures the rate
// from the frames' own capture times (not their arrival: a replay may run 20 x faster): frame
// numbers over capture time across the recent frames, so that drops (numbers that skip) count
// and jitter averages out; a restart or a clock jump starts the measurement again. Pure.
#pragma once

#include <cstdint>
#include <deque>
#include <optional>
#include <utility>

namespace mvalign::transport {

class FrameRateCheck {
 public:
  // `configured_hz`: the rate assumed; `tolerance`: the relative mismatch that counts.
  explicit FrameRateCheck(double configured_hz, double tolerance = 0.02, int frames = 60)
      : configured_hz_(configured_hz), tolerance_(tolerance), frames_(frames) {}

  // A frame's number and capture time [ns]. Returns the measured rate [Hz] once, the first time
  // `frames` consecutive pairs say the rate is off by more than the tolerance.
  std::optional<double> add(std::int64_t frame_index, std::int64_t capture_t_ns);
  // The rate of the recent frames [Hz]; NaN until there are enough.
  double measured_hz() const;

 private:
  double configured_hz_, tolerance_;
  int frames_;
  std::deque<std::pair<std::int64_t, std::int64_t>> recent_;  // frame number, capture time [ns]
  bool reported_ = false;
};

}  // namespace mvalign::transport
