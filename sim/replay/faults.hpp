// Faults a replay injects into a session's message stream, so that the daemon's handling of a
// bad network and bad senders is tested on purpose: drops, reorders, duplicates, truncated and
// malformed buffers, a publisher restart, a clock jump, a stalled stream. Pure: messages in,
// messages out, decided by a seeded generator; the replayer sends what comes out.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "core/status.hpp"
#include "io/recording/session_recording.hpp"

namespace mvalign::sim {

struct Fault {
  enum class Kind { kDrop, kReorder, kDuplicate, kTruncate, kMalformed, kRestart, kClockJump, kStall };
  Kind kind;
  double probability = 0;    // drop, reorder, duplicate, truncate, malformed: per message
  double at_s = 0;           // restart, clock jump, stall: seconds after the first message (log time)
  double amount_s = 0;       // clock jump: added to the senders' clocks [s]; stall: how long [s]
  std::string topic;         // only messages on this topic ("" all)
};

// "drop=0.01", "reorder=0.02@/keypoints", "restart=30", "clockjump=20:+1.5", "stall=/mocap:40:3", ...
Result<Fault> parse_fault(const std::string& spec);
std::string fault_help();

// What the injector did, per kind, for the test to compare with what the receiver reports.
struct FaultCounts {
  std::uint64_t passed = 0, dropped = 0, reordered = 0, duplicated = 0, truncated = 0, malformed = 0, stalled = 0;
  int restarts = 0, clock_jumps = 0;
};

class FaultInjector {
 public:
  FaultInjector(std::vector<Fault> faults, std::uint32_t seed);
  // Feeds one message; returns those to send now (zero, one or more). `restart` is set when the
  // publisher must close and reopen its socket before sending them.
  std::vector<recording::RecordedMessage> feed(recording::RecordedMessage message, bool* restart);
  std::vector<recording::RecordedMessage> flush();  // a message held back for reordering
  const FaultCounts& counts() const { return counts_; }

 private:
  bool applies(const Fault& f, const std::string& topic) const { return f.topic.empty() || f.topic == topic; }
  std::vector<Fault> faults_;
  std::mt19937 rng_;
  std::optional<std::uint64_t> first_ns_;
  std::optional<recording::RecordedMessage> held_;
  std::vector<bool> fired_;            // one-shot faults (restart, clock jump)
  std::int64_t clock_shift_ns_ = 0;
  bool restarted_ = false;
  std::map<std::string, std::uint64_t> seq_offset_;  // per topic, after a restart: its sequence starts again at 0
  FaultCounts counts_;
};

}  // namespace mvalign::sim
