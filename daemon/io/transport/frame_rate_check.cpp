#include "io/transport/frame_rate_check.hpp"

#include <cmath>

namespace mvalign::transport {

std::optional<double> FrameRateCheck::add(std::int64_t frame_index, std::int64_t capture_t_ns) {
  if (!recent_.empty()) {
    const auto [last_index, last_t_ns] = recent_.back();
    if (frame_index == last_index) return std::nullopt;  // a duplicate
    // Numbers that go back or leap, time that goes back or leaps: measure afresh.
    if (frame_index < last_index || frame_index - last_index > 10 || capture_t_ns <= last_t_ns || capture_t_ns - last_t_ns > 2'000'000'000)
      recent_.clear();
  }
  recent_.emplace_back(frame_index, capture_t_ns);
  if (recent_.size() > static_cast<std::size_t>(frames_) + 1) recent_.pop_front();
  const double hz = measured_hz();
  if (reported_ || !std::isfinite(hz) || std::abs(hz / configured_hz_ - 1) <= tolerance_) return std::nullopt;
  reported_ = true;
  return hz;
}

double FrameRateCheck::measured_hz() const {
  if (recent_.size() < static_cast<std::size_t>(frames_) + 1) return NAN;
  const double frames = static_cast<double>(recent_.back().first - recent_.front().first);
  const double seconds = static_cast<double>(recent_.back().second - recent_.front().second) * 1e-9;
  return frames / seconds;
}

}  // namespace mvalign::transport
