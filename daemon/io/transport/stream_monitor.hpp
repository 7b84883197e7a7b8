// Health of one input stream from the sequence numbers and arrival times of its messages:
// drops (gaps), reorders, duplicates, publisher restarts, rejected buffers, rate and stalls.
// And a small latency summary (p50/p99 over the latest samples). Pure: times are passed in.
#pragma once

#include <cstdint>
#include <deque>
#include <map>
#include <string>
#include <vector>

#include "core/messages.hpp"

namespace mvalign::transport {

enum class Arrival { kNew, kDuplicate, kReordered, kRestart };

class StreamMonitor {
 public:
  explicit StreamMonitor(std::string name) : name_(std::move(name)) {}
  // One decoded message from `source` with sequence number `seq`, received at now_ns.
  Arrival on_message(const std::string& source, std::uint64_t seq, std::int64_t now_ns);
  void on_rejected() { ++rejected_; }
  bool stalled(std::int64_t now_ns, double stall_s) const;
  StreamStats stats(std::int64_t now_ns, double stall_s) const;
  std::uint64_t received() const { return received_; }
  std::uint64_t restarts() const { return restarts_; }
  std::int64_t last_ns() const { return last_ns_; }

 private:
  std::string name_;
  std::map<std::string, std::uint64_t> next_seq_;  // per source: the sequence number we expect next
  std::uint64_t received_ = 0, dropped_ = 0, reordered_ = 0, duplicated_ = 0, rejected_ = 0, restarts_ = 0;
  std::int64_t last_ns_ = 0;
  std::deque<std::int64_t> recent_ns_;  // arrivals in the last second, for the rate
};

class LatencySummary {
 public:
  explicit LatencySummary(std::size_t keep = 4096) : keep_(keep) {}
  void add(double ms);
  double percentile(double q) const;  // 0 when empty
  std::size_t count() const { return total_; }

 private:
  std::size_t keep_, total_ = 0;
  std::deque<double> samples_;
};

}  // namespace mvalign::transport
