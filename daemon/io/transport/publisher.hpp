// The sending end of every stream: one ZeroMQ PUB (or XPUB) socket that publishes
// [topic, Envelope] messages, numbered per payload kind so that receivers see gaps, with the
// topic taken from the payload (topics.hpp). Used by mvalignd's outputs, the replayer and
// mvalign-capture alike.
//
// Two ways to meet a slow subscriber: a PUB drops at its high-water mark, silently (ZeroMQ does
// not tell the sender; the subscriber sees the gap in the sequence numbers), so that a live
// camera never waits for a viewer; or `keep_all` makes the socket an XPUB that refuses instead,
// and send() waits for room (replays and files: nothing may be lost; what still fails is counted).
#pragma once

#include <atomic>
#include <cstdint>
#include <map>
#include <span>
#include <string>
#include <string_view>
#include <zmq.hpp>

#include "core/messages.hpp"
#include "core/status.hpp"

namespace mvalign::transport {

struct PublisherOptions {
  std::string endpoint;
  bool bind = true;            // bound, like a server; false: connect to a bound subscriber
  int send_hwm = 1000;         // messages queued per subscriber
  bool keep_all = false;       // XPUB without drops: send() waits for room instead
  int linger_ms = 500;         // on close, how long queued messages may still go out [ms]
  std::string curve_secret;    // 32 raw bytes: a CURVE server (only clients with its public key); empty: plain
  Status check() const;
};

class Publisher {
 public:
  Publisher() = default;
  // Errors name the endpoint ("tcp://127.0.0.1:5601: Address already in use").
  static Result<Publisher> open(zmq::context_t& ctx, const PublisherOptions& options, std::string source);

  // Sends `payload` as an Envelope from this publisher's source, sent at `t_ns` on `clock`.
  // Returns the encoded Envelope (for a recording); empty when it was dropped (counted).
  std::string publish(const Payload& payload, std::int64_t t_ns, ClockSource clock, double wait_s = 0);
  // A VideoFrame whose pixels are `pixels` (frame.data is not read), numbered like publish()'s.
  std::string publish_video(const VideoFrame& frame, std::span<const std::uint8_t> pixels, std::int64_t t_ns, ClockSource clock, double wait_s = 0);
  // An encoded Envelope on `topic` (a replay). With keep_all, waits up to `wait_s` for room, or
  // until `stop` is set.
  bool send(std::string_view topic, std::span<const std::uint8_t> envelope, double wait_s = 0, const std::atomic<bool>* stop = nullptr);
  // XPUB (keep_all) only: waits for a first subscription; ZeroMQ drops what nobody subscribed to.
  bool wait_for_subscriber(double seconds, const std::atomic<bool>* stop = nullptr);

  std::uint64_t sent() const { return sent_; }
  std::uint64_t dropped() const { return dropped_; }
  const std::string& endpoint() const { return options_.endpoint; }
  void close();

 private:
  void drain_subscriptions();
  std::string sent_or_empty(std::string bytes, std::string_view topic, double wait_s);
  PublisherOptions options_;
  std::string source_;
  zmq::socket_t socket_;
  std::map<std::size_t, std::uint64_t> next_seq_;  // per payload kind (variant index)
  std::uint64_t sent_ = 0, dropped_ = 0;
};

// With a 32-byte secret key the socket becomes a CURVE server: only clients that know its public
// key connect, and the traffic is encrypted. An empty key: plain.
void make_curve_server(zmq::socket_t& socket, const std::string& secret_key);

// CLOCK_MONOTONIC and CLOCK_REALTIME of this host [ns].
std::int64_t monotonic_ns();
std::int64_t realtime_ns();

}  // namespace mvalign::transport
