// Which box counter a stream's frames carry: counter = frame number + offset, an integer the box
// cannot know (it counts from its own start, the camera and the mocap system from theirs). Each
// frame stamped on the host clock of the box's edges votes for the offset of the edge nearest its
// stamp less the stated latency; the offset holds once enough recent votes agree. Right when the
// latency is known to better than half a frame period; a stamp half-way between two edges (the
// latency stated wrong) is no vote. Pure.
#pragma once

#include <cstdint>
#include <deque>
#include <map>
#include <optional>

#include "core/status.hpp"

namespace mvalign {

struct CounterVoteOptions {
  int min_votes = 30;       // before an offset holds
  int max_votes = 600;      // recent votes counted
  double min_share = 0.9;   // of the recent votes for the offset held
  double max_off_edge = 0.3;  // a stamp further than this from its edge [periods] is no vote
  Status check() const;
};

class CounterVote {
 public:
  explicit CounterVote(const CounterVoteOptions& options = {}) : options_(options) {}
  // `counter`: the (fractional) counter at the frame's stamp less its latency.
  void vote(std::int64_t frame_number, double counter);
  std::optional<std::int64_t> offset() const;
  double share() const;                          // of the recent votes for the leading offset
  std::uint64_t votes() const { return votes_; }
  std::uint64_t off_edge() const { return off_edge_; }  // stamps that were no vote
  void reset();

 private:
  CounterVoteOptions options_;
  std::deque<std::int64_t> recent_;
  std::map<std::int64_t, int> count_;  // offset -> votes among recent_
  std::uint64_t votes_ = 0, off_edge_ = 0;
};

}  // namespace mvalign
