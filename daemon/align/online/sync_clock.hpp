// Camera frames and mocap frames on one clock, from a sync box's edges (the global temporal
// map from hardware timestamps when present). The box timestamps an edge per
// camera exposure and per mocap frame on its own clock, with a counter per channel; the camera
// channel's counter is the frame number the detector's frames carry, the mocap channel's the
// mocap frame number. A line per channel (box time against counter, least squares over the
// recent edges: drift is followed) maps a video frame to the mocap frame exposed with it.
// Pure: fed SyncEvents as they arrive.
#pragma once

#include <cstdint>
#include <deque>
#include <optional>
#include <utility>

#include "core/messages.hpp"
#include "core/status.hpp"

namespace mvalign {

struct SyncClockOptions {
  int camera_channel = 0, mocap_channel = 1;
  int min_edges = 20;        // per channel before it maps anything
  int max_edges = 2000;      // per channel in the fit (the recent ones)
  Status check() const;
};

class SyncClock {
 public:
  explicit SyncClock(const SyncClockOptions& options = {}) : options_(options) {}
  // Falling edges and other channels are ignored; an edge far off its channel's line (a glitch)
  // is rejected; a counter that goes back (the box restarted) starts that channel again.
  void feed(const SyncEvent& e);
  bool ready() const;
  // The mocap frame number (fractional) exposed at the moment of camera frame `video_index`.
  std::optional<double> mocap_frame_of(std::int64_t video_index) const;
  std::uint64_t rejected() const { return rejected_; }
  void reset();

 private:
  struct Channel {
    std::deque<std::pair<std::int64_t, std::int64_t>> edges;  // counter, box time [ns]
    // t = a + b * (counter - origin) [ns], refitted on each edge
    double a = 0, b = 0;
    std::int64_t origin = 0;
    bool fitted = false;
    void refit();
    double at(double counter) const { return a + b * (counter - origin); }
  };
  void add(Channel* c, const SyncEvent& e);

  SyncClockOptions options_;
  Channel camera_, mocap_;
  std::uint64_t rejected_ = 0;
};

}  // namespace mvalign
