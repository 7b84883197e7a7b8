#include "align/online/commit_ledger.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "align/pipeline/warp_tools.hpp"

namespace mvalign {

void CommitLedger::start(std::int64_t frame) { first_ = committed_until_ = published_until_ = warp_from_ = frame; }

void CommitLedger::reset() {
  warp_s_.clear();
  first_ = committed_until_ = published_until_ = warp_from_ = 0;
}

void CommitLedger::add_row() { warp_s_.push_back(std::numeric_limits<double>::quiet_NaN()); }

int CommitLedger::smoothing_half() const {
  return std::min(static_cast<int>(std::lround(options_.smoothing_s * options_.video_rate_hz)), options_.lag_frames / 2);
}

void CommitLedger::commit_until(std::int64_t last, const LinearWarpLock& lock, double fallback_s) {
  for (; committed_until_ <= last; ++committed_until_) {
    const std::size_t r = row(committed_until_);
    double& w = warp_s_[r];
    const double before = r > 0 ? warp_s_[r - 1] : std::numeric_limits<double>::quiet_NaN();
    if (!std::isfinite(w) && lock.locked()) w = lock.at(committed_until_);
    if (!std::isfinite(w)) w = std::isfinite(before) ? before + 1.0 / options_.video_rate_hz : fallback_s;
    if (r > 0 && committed_until_ > warp_from_ && std::isfinite(before)) w = std::max(w, before);
  }
}

double CommitLedger::smoothed_warp_s(std::int64_t frame) const {
  // Over the committed frames of the warp the frame belongs to (a reacquisition starts another),
  // as the offline method smooths its warp.
  const bool current = frame >= warp_from_;
  const std::int64_t from = current ? current_from() : first_;
  const std::int64_t to = current ? committed_until_ : warp_from_;  // one past the last
  const auto at = [&](int r) { return warp_s_[static_cast<std::size_t>(r)]; };  // [s]: the jump threshold is in seconds too
  const auto row_of = [&](std::int64_t f) { return static_cast<int>(f - first_); };
  return smoothed_warp_at(at, row_of(from), row_of(to - 1), row_of(frame), smoothing_half(), options_.cliff_s);
}

void CommitLedger::publish(bool all, const std::function<void(std::int64_t, double)>& emit) {
  const std::int64_t until = all ? committed_until_ : committed_until_ - smoothing_half();
  for (; published_until_ < until; ++published_until_) {
    double t = smoothed_warp_s(published_until_);
    // Never back in mocap time within a warp (fits over spans that shrink near its ends may).
    if (published_until_ > first_ && published_until_ != warp_from_) t = std::max(t, last_published_s_);
    last_published_s_ = t;
    emit(published_until_, t);
  }
}

void CommitLedger::drop_front(std::int64_t rows) {
  warp_s_.erase(warp_s_.begin(), warp_s_.begin() + static_cast<std::ptrdiff_t>(std::min<std::size_t>(static_cast<std::size_t>(rows), warp_s_.size())));
  first_ += rows;
}

}  // namespace mvalign
