// The receiving end of a daemon's inputs: SUB sockets connected to every input endpoint, each
// message verified and decoded (io/wire), booked by the monitor of its stream (sequence gaps,
// duplicates, restarts, rejected buffers, stalls), passed by the input gate (one source per
// stream, plausible frames) and its sender's clock watched for jumps. What is new is handed on; what is wrong is counted and named through the `note` callback,
// never thrown: the daemon does not stop for bad input.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <vector>
#include <zmq.hpp>

#include "core/messages.hpp"
#include "core/status.hpp"
#include "io/transport/input_gate.hpp"
#include "io/transport/stream_monitor.hpp"
#include "io/transport/topics.hpp"

namespace mvalign::transport {

// A sender clock that jumps: a step in its timestamps far from the stream's usual step.
class ClockWatch {
 public:
  // The jump [s] beyond the usual step, if this timestamp [ns] is one.
  std::optional<double> on(std::int64_t sender_ns);

 private:
  std::int64_t last_ns_ = 0;
  double typical_s_ = 0;
};

struct Delivery {
  const Message& message;
  std::span<const std::uint8_t> envelope;  // the verified bytes (valid during the callback)
  std::optional<InputStream> stream;       // none: not an input (another process's Status, ...)
};

class InputHub {
 public:
  using Deliver = std::function<void(const Delivery&)>;
  using Note = std::function<void(const std::string& kind, const std::string& detail)>;

  InputHub() = default;
  // SUB sockets connected (not bound) to each endpoint, subscribed to every topic.
  struct Options {
    int receive_hwm = 100000;                  // messages queued per input
    int max_message_bytes = 64 << 20;   // a larger message drops its connection (ZMQ_MAXMSGSIZE)
    InputLimits limits;
  };
  static Result<InputHub> open(zmq::context_t& ctx, const std::vector<std::string>& endpoints, const Options& options, Note note);

  // One poll item per endpoint, for the caller's loop.
  void append_poll_items(std::vector<zmq::pollitem_t>* items);
  std::size_t size() const { return sockets_.size(); }
  // Takes up to `max` waiting messages from input `i`, received at now_ns: each new one goes to `deliver`.
  std::size_t drain(std::size_t i, std::int64_t now_ns, std::size_t max, const Deliver& deliver);
  // One message as it came off a socket (its parts): what drain() does with each. Public for tests.
  void take(const std::vector<zmq::message_t>& parts, std::int64_t now_ns, const Deliver& deliver);

  // Connections ZeroMQ dropped since the last call (a publisher gone, or a message over the size
  // limit, which ZeroMQ answers by closing the connection): each named through `note`.
  void check_connections();

  const StreamMonitor& monitor(InputStream s) const { return monitors_[static_cast<std::size_t>(s)]; }
  std::vector<StreamStats> stats(std::int64_t now_ns, double stall_s) const;
  void close();

 private:
  std::vector<zmq::socket_t> sockets_;
  std::vector<zmq::socket_t> connection_events_;  // per input: its socket monitor's disconnections
  Note note_;
  InputGate gate_;
  std::array<StreamMonitor, 4> monitors_{StreamMonitor("mocap"), StreamMonitor("keypoints"), StreamMonitor("video"), StreamMonitor("sync")};
  std::array<ClockWatch, 4> clocks_;
};

// Reads one multipart message (up to 8 parts) without waiting; false when none is there.
bool receive_multipart(zmq::socket_t& socket, std::vector<zmq::message_t>* parts);

}  // namespace mvalign::transport
