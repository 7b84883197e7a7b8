// A session with the sync box over any ByteTransport: HELLO (the protocol's version checked),
// the trigger outputs configured, START; then edges turned into SyncEvents that carry the box's
// time and the host's (through a BoxClockModel fed by pings every `ping_interval_s`). Bad frames
// and lost ones are counted (SyncBoxDecoder); a transport error ends the session (the owner
// reopens the transport and starts a new one: nothing earlier is lost).
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "core/messages.hpp"
#include "core/status.hpp"
#include "io/syncbox/box_clock_model.hpp"
#include "io/syncbox/byte_transport.hpp"
#include "io/syncbox/syncbox_decoder.hpp"

namespace mvalign {

// One trigger output, in seconds (turned into the box's ticks once its HELLO gives the rate).
struct TriggerOutput {
  int output = 0;
  enum class Mode { kOff, kFollow, kFree } mode = Mode::kFollow;
  int input = 0;             // FOLLOW: the input (the mocap sync) whose rate x mul / div it runs at
  int mul = 1, div = 1;
  double phase_s = 0;        // after the input edge [s]
  double pulse_s = 0.001;    // high time [s]
  double rate_hz = 30;       // FREE
};

struct SyncBoxLinkOptions {
  std::vector<TriggerOutput> outputs;
  int led_output = -1;         // the LED shows the frame code of this output; -1: off
  double ping_interval_s = 0.5;
  double reply_timeout_s = 1.0;
  BoxClockOptions clock;
  Status check() const;
};

class SyncBoxLink {
 public:
  using HostClock = std::function<std::int64_t()>;  // the host clock SyncEvents are converted to [ns]
  SyncBoxLink(ByteTransport* transport, SyncBoxLinkOptions options, HostClock now, ClockSource host_clock);

  Status start();
  // Reads what the box sends for up to `timeout_ms`, pings when one is due; appends edges.
  Status poll(int timeout_ms, std::vector<SyncEvent>* out);
  Status stop();

  const sb_hello_reply& hello() const { return hello_; }
  const DecoderCounters& counters() const { return decoder_.counters(); }
  const BoxClockModel& clock() const { return clock_; }
  std::uint64_t box_errors() const { return box_errors_; }  // ERROR frames the box sent (our frames it could not read)
  const sb_status& last_status() const { return status_; }

 private:
  Status send(std::uint8_t type, const std::uint8_t* payload, std::uint8_t n);
  Status ping();
  // Sends a request and reads until its answer (an ACK of `type`, or a message of `answer_type`).
  Status request(std::uint8_t type, const std::uint8_t* payload, std::uint8_t n, std::uint8_t answer_type, BoxMessage* answer);
  Status read_some(int timeout_ms, std::vector<BoxMessage>* messages);
  void take(const BoxMessage& m, std::vector<SyncEvent>* out);
  SyncEvent event_of(const BoxEdge& e) const;

  ByteTransport* transport_;
  SyncBoxLinkOptions options_;
  HostClock now_;
  ClockSource host_clock_;
  SyncBoxDecoder decoder_;
  BoxClockModel clock_;
  sb_hello_reply hello_{};
  sb_status status_{};
  std::uint16_t seq_ = 0;
  std::uint32_t ping_id_ = 0;
  std::int64_t ping_sent_ns_ = 0, next_ping_ns_ = 0;
  bool ping_outstanding_ = false;
  std::uint64_t box_errors_ = 0;
  std::vector<BoxEdge> early_edges_;  // edges read while waiting for an answer
};

}  // namespace mvalign
