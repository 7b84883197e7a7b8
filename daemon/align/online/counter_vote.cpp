#include "align/online/counter_vote.hpp"

#include <cmath>

namespace mvalign {

Status CounterVoteOptions::check() const {
  if (min_votes < 1 || max_votes < min_votes) return invalid_argument("sync.min_votes must be >= 1 and sync.max_votes >= it");
  if (!(min_share > 0.5 && min_share <= 1)) return invalid_argument("sync.min_share must be in (0.5, 1]");
  if (!(max_off_edge > 0 && max_off_edge < 0.5)) return invalid_argument("sync.max_off_edge must be in (0, 0.5) periods");
  return Status::ok();
}

void CounterVote::vote(std::int64_t frame_number, double counter) {
  if (!std::isfinite(counter)) return;
  const double nearest = std::round(counter);
  if (std::abs(counter - nearest) > options_.max_off_edge) {
    ++off_edge_;
    return;
  }
  const std::int64_t offset = static_cast<std::int64_t>(nearest) - frame_number;
  recent_.push_back(offset);
  ++count_[offset];
  ++votes_;
  if (static_cast<int>(recent_.size()) > options_.max_votes) {
    if (--count_[recent_.front()] == 0) count_.erase(recent_.front());
    recent_.pop_front();
  }
}

double CounterVote::share() const {
  int top = 0;
  for (const auto& [offset, n] : count_) top = std::max(top, n);
  return recent_.empty() ? 0.0 : static_cast<double>(top) / static_cast<double>(recent_.size());
}

std::optional<std::int64_t> CounterVote::offset() const {
  for (const auto& [offset, n] : count_)
    if (n >= options_.min_votes && n >= options_.min_share * static_cast<double>(recent_.size())) return offset;
  return std::nullopt;
}

void CounterVote::reset() {
  recent_.clear();
  count_.clear();
  votes_ = off_edge_ = 0;
}

}  // namespace mvalign
