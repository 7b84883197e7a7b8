// Publishes a session over ZeroMQ with its original timing: at real time, N times faster, or as
// fast as the receivers take it, with faults on request (faults.hpp). One XPUB endpoint, bound
// like a mocap server's; each message is two frames [topic, Envelope]. The publisher waits for a
// subscriber before the first message (ZeroMQ drops messages nobody has subscribed to yet).
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "core/status.hpp"
#include "io/recording/session_recording.hpp"
#include "sim/replay/faults.hpp"

namespace mvalign::sim {

struct ReplayOptions {
  std::string endpoint = "tcp://127.0.0.1:5601";
  double speed = 1.0;                  // x real time; 0: as fast as the receivers take it (nothing lost)
  std::vector<Fault> faults;
  std::uint32_t seed = 1;
  std::set<std::string> topics;        // only these ("" : all)
  double wait_subscriber_s = 10;       // before the first message, and after a restart
  int send_hwm = 1000;                 // messages queued per subscriber
  double receiver_timeout_s = 10;      // as-fast-as-possible: give up when nothing is taken this long
  const std::atomic<bool>* stop = nullptr;  // set to end early (SIGINT)
  Status check() const;
};

struct ReplayReport {
  std::map<std::string, std::uint64_t> sent;  // per topic, as sent (after faults)
  std::uint64_t not_taken = 0;         // timed replay: the receivers' queues were full, message lost
  FaultCounts faults;
  double wall_s = 0, log_span_s = 0;   // how long it took, and how much session time it covered
  std::string to_json() const;
};

// Messages in log-time order; nullopt at the end.
using MessageSource = std::function<Result<std::optional<recording::RecordedMessage>>()>;
MessageSource recording_source(recording::Player* player);
MessageSource vector_source(const std::vector<recording::RecordedMessage>* messages);

Result<ReplayReport> replay(const MessageSource& next, const ReplayOptions& options);

}  // namespace mvalign::sim
