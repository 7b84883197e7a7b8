#include "io/transport/stream_monitor.hpp"

#include <algorithm>

namespace mvalign::transport {

Arrival StreamMonitor::on_message(const std::string& source, std::uint64_t seq, std::int64_t now_ns) {
  last_ns_ = now_ns;
  recent_ns_.push_back(now_ns);
  while (!recent_ns_.empty() && recent_ns_.front() < now_ns - 1'000'000'000) recent_ns_.pop_front();
  auto it = next_seq_.find(source);
  if (it == next_seq_.end()) {
    next_seq_[source] = seq + 1;
    ++received_;
    return Arrival::kNew;
  }
  std::uint64_t& next = it->second;
  if (seq == next) {
    ++next;
    ++received_;
    return Arrival::kNew;
  }
  if (seq > next) {  // a gap: what lies between was lost (a late one will count as reordered)
    dropped_ += seq - next;
    next = seq + 1;
    ++received_;
    return Arrival::kNew;
  }
  // seq < next: the one just before is a duplicate; far behind (or back to 0) a restarted sender.
  if (seq + 1 == next) {
    ++duplicated_;
    return Arrival::kDuplicate;
  }
  if (seq == 0 || next - seq > 1000) {
    ++restarts_;
    next = seq + 1;
    ++received_;
    return Arrival::kRestart;
  }
  ++reordered_;
  if (dropped_ > 0) --dropped_;  // it was counted as a gap when its successor came
  ++received_;
  return Arrival::kReordered;
}

bool StreamMonitor::stalled(std::int64_t now_ns, double stall_s) const {
  return received_ > 0 && now_ns - last_ns_ > static_cast<std::int64_t>(stall_s * 1e9);
}

StreamStats StreamMonitor::stats(std::int64_t now_ns, double stall_s) const {
  StreamStats s;
  s.name = name_;
  std::size_t in_last_second = 0;
  for (std::int64_t t : recent_ns_) in_last_second += t >= now_ns - 1'000'000'000;
  s.rate_hz = static_cast<float>(in_last_second);
  s.received = received_;
  s.dropped = dropped_;
  s.reordered = reordered_;
  s.duplicated = duplicated_;
  s.rejected = rejected_;
  s.last_t_ns = last_ns_;
  s.stalled = stalled(now_ns, stall_s);
  return s;
}

void LatencySummary::add(double ms) {
  samples_.push_back(ms);
  ++total_;
  if (samples_.size() > keep_) samples_.pop_front();
}

double LatencySummary::percentile(double q) const {
  if (samples_.empty()) return 0;
  std::vector<double> v(samples_.begin(), samples_.end());
  const auto k = static_cast<std::size_t>(std::clamp(q, 0.0, 1.0) * static_cast<double>(v.size() - 1));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

}  // namespace mvalign::transport
