// What may reach the aligner. A message that decodes can still be no real frame: a negative
// frame number, a numbering that leaps by centuries, mocap at 10^9 Hz or in millimetres sent as
// metres, thousands of persons. One such message would otherwise reset the aligner (a long gap
// starts it again) or make it allocate without bound, so the gate refuses it with its reason.
// And the aligner takes one mocap and one keypoint source at a time: the one configured, else the
// first that sends a plausible frame; a second publisher of the same stream (a stray bridge, a
// flood) is refused while the one followed is live.
// Pure: arrival times are passed in.
#pragma once

#include <climits>
#include <cstdint>
#include <map>
#include <optional>
#include <string>

#include "core/messages.hpp"
#include "io/transport/topics.hpp"

namespace mvalign::transport {

struct InputLimits {
  double max_mocap_rate_hz = 2000;  // the fastest optical systems at full body
  double max_joint_distance_m = 100;  // from the world origin: beyond, a unit is wrong (mm as m)
  double max_keypoint_px = 1e5;       // |x|, |y|: beyond any sensor
  std::size_t max_persons = 64, max_markers = 4096;
  double max_video_rate_hz = 1000;    // bounds a keypoint frame index's step over time
  double max_jump_s = 3600;           // a numbering may step this much beyond the time elapsed, either way
  int rejump_frames = 30;             // in-step frames after a jump that make it the numbering
  double follow_stall_s = 2;          // the source followed may be replaced after this silence
  std::size_t max_sources = 64;       // per stream (bounded memory under a flood of names)
  std::string mocap_source, keypoints_source;  // the sources to follow; empty: the first plausible one
};

class InputGate {
 public:
  explicit InputGate(InputLimits limits = {});

  // Before the stream's monitor: a source other than the one followed; nullopt when it may pass.
  std::optional<std::string> refuse_source(InputStream stream, const std::string& source, std::int64_t now_ns);
  // After it: a message that cannot be a real frame, or a numbering jump not yet confirmed. A
  // source is followed from its first message that passes (so that nonsense cannot take a stream).
  std::optional<std::string> refuse_content(InputStream stream, const Message& m, std::int64_t now_ns);
  // A publisher that started again (its sequence numbers from 0) may number its frames afresh.
  void restart(InputStream stream, const std::string& source);

 private:
  static constexpr std::int64_t kNone = INT64_MIN;
  struct Numbering {
    std::int64_t last = kNone, last_ns = 0;
    std::int64_t candidate = kNone;  // a jumped-to numbering being confirmed, and how many agree
    int agreeing = 0;
  };
  std::optional<std::string> refuse_jump(Numbering* n, std::int64_t number, double rate_hz, std::int64_t now_ns);
  std::optional<std::string> implausible(InputStream stream, const Message& m, std::int64_t now_ns);

  InputLimits limits_;
  std::map<std::string, Numbering> numbering_[4];  // per stream, per source
  std::string followed_[4];
  bool pinned_[4] = {};  // followed by configuration, never replaced
  std::int64_t followed_last_ns_[4] = {};
};

}  // namespace mvalign::transport
