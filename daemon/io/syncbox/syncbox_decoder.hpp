// The host's reading of the sync box's byte stream: frames checked (COBS, CRC, sequence numbers),
// payloads decoded, each edge's 32-bit counter extended to 64 bits per channel and its box
// ticks turned into box nanoseconds. Pure (no I/O): the link feeds it what the transport read,
// and the simulator and recordings feed it stored bytes: one decoder for all.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "core/messages.hpp"
#include "protocol/syncbox_protocol.h"

namespace mvalign {

// What the box said, one decoded message at a time.
struct BoxEdge {
  std::uint8_t channel = 0;  // an input number, or SB_OUTPUT_CHANNEL(k)
  bool rising = true;
  std::uint64_t counter = 0; // 64-bit, across the box's 32-bit wraps
  std::int64_t box_ns = 0;
};

struct BoxMessage {
  std::uint8_t type = 0;     // enum sb_type
  std::uint16_t seq = 0;
  sb_hello_reply hello{};
  sb_ack ack{};
  sb_pong pong{};
  sb_status status{};
  sb_error error{};
  std::vector<BoxEdge> edges;  // SB_EDGES
  std::uint32_t edges_dropped_total = 0;
};

struct DecoderCounters {
  std::uint64_t frames = 0, bad_crc = 0, too_long = 0, bad_framing = 0, bad_payload = 0, unknown_type = 0;
  std::uint64_t seq_gaps = 0, frames_lost = 0;  // frames missing by their sequence numbers
  std::uint64_t edges = 0, edges_dropped_by_box = 0;
  std::uint64_t counter_gaps = 0;  // edges missing by their channel counters (the box's drops show here too)
  std::uint64_t bad() const { return bad_crc + too_long + bad_framing + bad_payload + unknown_type; }
  std::string describe() const;
};

class SyncBoxDecoder {
 public:
  // The box's tick rate (from its HELLO_REPLY); edges are in box ns once it is known.
  void set_timer_hz(std::uint32_t hz) { timer_hz_ = hz; }
  std::uint32_t timer_hz() const { return timer_hz_; }
  // Bytes in; the messages they completed out. Bad frames are counted and skipped.
  std::vector<BoxMessage> feed(std::span<const std::uint8_t> bytes);
  const DecoderCounters& counters() const { return counters_; }
  std::int64_t box_ns_of(std::uint64_t ticks) const;
  // Starts the per-channel counters and the sequence afresh (the box was started again).
  void restart();

 private:
  std::optional<BoxMessage> decode(const sb_packet& p);
  std::uint64_t extend_counter(std::uint8_t channel, std::uint32_t low);

  sb_reader reader_ = [] { sb_reader r; sb_reader_init(&r); return r; }();
  std::uint32_t timer_hz_ = 1'000'000;
  bool seq_known_ = false;
  std::uint16_t next_seq_ = 0;
  struct ChannelCount { bool seen = false; std::uint64_t last = 0; };
  std::array<ChannelCount, 256> channels_{};
  DecoderCounters counters_;
};

}  // namespace mvalign
