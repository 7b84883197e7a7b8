// When the camera captures and how its frames reach us: the nominal rate, where the first frame
// falls on the performance's timeline, a clock that drifts, timestamp jitter, and frames dropped
// or delivered twice on the way.
#pragma once

#include <cstdint>
#include <vector>

#include "core/status.hpp"

namespace mvalign::sim {

struct VideoClockOptions {
  double rate_hz = 30;                 // nominal: 29.97, 30, 50, 60 ...
  double start_s = 3.0;                // first capture, on the video performer's timeline [s]
  double duration_s = 0;               // 0: until `end_s` of the caller
  double drift_ppm = 0;                // the camera runs this much fast (+) or slow (-)
  double jitter_s = 0;                 // sd of the timestamps around the true capture time [s]
  double drop_probability = 0;         // a captured frame never arrives
  double duplicate_probability = 0;    // a frame arrives twice
  std::int64_t clock_origin_ns = 1'000'000'000;  // the camera clock's reading at capture 0 [ns]
  Status check() const;
};

struct DeliveredFrame {
  std::int64_t index = 0;              // 0, 1, 2 ... as delivered (what a file's frame number says)
  std::int64_t capture = 0;            // capture count on the camera (gaps where frames were dropped)
  double true_time_s = 0;              // on the video performer's timeline [s]
  std::int64_t stamp_ns = 0;           // the camera clock's timestamp, jitter included [ns]
  std::uint32_t dropped_before = 0;
  bool duplicate = false;
};

// Frames captured until `end_s` on the performer's timeline (or for `duration_s`).
std::vector<DeliveredFrame> deliver_frames(const VideoClockOptions& options, double end_s, std::uint32_t seed);

}  // namespace mvalign::sim
