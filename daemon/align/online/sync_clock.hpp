// Camera frames and mocap frames on one clock, from a sync box's edges (the global temporal
// map from hardware timestamps when present). The box timestamps an edge per camera exposure and
// per mocap frame on its own clock, with a counter per channel that counts from the box's start;
// a line per channel (box time against counter, least squares over the recent edges: drift is
// followed) maps a video frame to the mocap frame exposed with it.
// The counters are not the streams' frame numbers: counter = frame number + offset, one integer
// per stream, set, or learnt from the data: the camera's from the box's LED code read back from
// the video (exact, whatever the latency), else, as the mocap's, from frames stamped on the host
// clock the box's edges are converted to (CounterVote: right when the stamps' latency is known to
// better than half a frame). Pure: fed SyncEvents and the frames' stamps as they arrive.
#pragma once

#include <cstdint>
#include <deque>
#include <optional>
#include <string>
#include <utility>

#include "align/online/counter_vote.hpp"
#include "align/online/led_code_reader.hpp"
#include "core/messages.hpp"
#include "core/status.hpp"

namespace mvalign {

struct SyncClockOptions {
  int camera_channel = 0, mocap_channel = 1;
  int min_edges = 20;        // per channel before it maps anything
  int max_edges = 2000;      // per channel in the fit (the recent ones)
  // counter - frame number: "auto" (learnt) or an integer
  std::string camera_offset = "auto", mocap_offset = "auto";
  double camera_latency_s = 0;  // a keypoint frame's capture_t_ns after its exposure edge (0: it is the exposure start) [s]
  double mocap_latency_s = 0;   // a mocap frame's arrival stamp after its sync edge, beyond the latency the frame reports [s]
  LedCodeReaderOptions led;
  CounterVoteOptions vote;
  Status check() const;
};

enum class OffsetSource : std::uint8_t { kUnknown = 0, kSet, kLedCode, kHostTimes };
const char* offset_source_name(OffsetSource s);

class SyncClock {
 public:
  explicit SyncClock(const SyncClockOptions& options = {});
  // Falling edges and other channels are ignored; an edge far off its channel's line (a glitch)
  // is rejected; a counter that goes back (the box restarted) starts that channel, and what was
  // learnt of its offset, again.
  void feed(const SyncEvent& e);
  // A video frame's stamp (capture_t_ns) and its LED region's level (negative: none).
  void feed_video(std::int64_t video_index, std::int64_t t_ns, ClockSource clock, float led_level);
  // A mocap frame's arrival stamp and the latency it reports (Vicon's total latency ...) [s].
  void feed_mocap(std::int64_t frame_number, std::int64_t arrival_t_ns, ClockSource clock, double reported_latency_s);
  bool ready() const;
  // The mocap frame number (fractional) exposed at the moment of camera frame `video_index`.
  std::optional<double> mocap_frame_of(std::int64_t video_index) const;

  std::optional<std::int64_t> camera_offset() const;
  std::optional<std::int64_t> mocap_offset() const;
  OffsetSource camera_offset_source() const;
  OffsetSource mocap_offset_source() const;
  const LedCodeReader& led() const { return led_; }
  const CounterVote& camera_votes() const { return camera_votes_; }
  const CounterVote& mocap_votes() const { return mocap_votes_; }
  std::uint64_t rejected() const { return rejected_; }
  bool seen() const { return !camera_.box.points.empty() || !mocap_.box.points.empty(); }
  // For a status line: "sync box: camera offset +71 (led code, 98 %), mocap offset unknown (...)".
  std::string describe() const;
  void reset();

 private:
  // t = a + b * (counter - origin) [ns] over the recent points, refitted on each.
  struct Line {
    std::deque<std::pair<std::int64_t, std::int64_t>> points;  // counter, time [ns]
    double a = 0, b = 0;
    std::int64_t origin = 0;
    bool fitted = false;
    void add(std::int64_t counter, std::int64_t t_ns, int max_points);
    double at(double counter) const { return a + b * (counter - origin); }
    double counter_at(double t_ns) const { return static_cast<double>(origin) + (t_ns - a) / b; }
  };
  struct Channel {
    Line box, host;  // box time, and host time where the events carry it
    ClockSource host_clock = ClockSource::kUnknown;
    bool ready(int min_edges) const { return box.fitted && static_cast<int>(box.points.size()) >= min_edges; }
  };
  void add(Channel* c, const SyncEvent& e, bool is_camera);
  void restart(bool is_camera);

  SyncClockOptions options_;
  std::optional<std::int64_t> set_camera_offset_, set_mocap_offset_;
  Channel camera_, mocap_;
  LedCodeReader led_;
  std::int64_t last_led_frame_ = 0;
  CounterVote camera_votes_, mocap_votes_;
  std::uint64_t rejected_ = 0;
};

}  // namespace mvalign
