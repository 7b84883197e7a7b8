// The simulated sync box speaks the box's own protocol: its edges become the EDGES frames a box
// would send (after its HELLO_REPLY; up to SB_MAX_EDGES_PER_FRAME a frame, or what its 5 ms flush
// gathered), and the session's SyncEvents are what the host's SyncBoxDecoder reads back from
// those bytes. So a simulated session exercises the real decoder, and the bytes can be checked
// against the edges bit for bit.
#pragma once

#include <cstdint>
#include <functional>
#include <utility>
#include <vector>

#include "core/messages.hpp"
#include "io/syncbox/syncbox_decoder.hpp"

namespace mvalign::sim {

struct PlannedEdge {
  std::int64_t log_ns = 0;  // when it happens on the session's log clock [ns]
  SyncEvent edge;           // t_ns: the box's clock at a whole microsecond [ns]
};

struct BoxBytes {
  std::int64_t log_ns = 0;  // when the box sends them
  std::vector<std::uint8_t> bytes;
};

constexpr std::uint32_t kSimBoxTimerHz = 1'000'000;
constexpr std::uint32_t kSimBoxId = 0x51B0C500;

// `edges` in time order.
std::vector<BoxBytes> sync_box_bytes(const std::vector<PlannedEdge>& edges);
// What the host reads from them: [log time ns, SyncEvent], the decoder's counters in `counters`.
// `host_of_box_ns`, where given, stands in for the host's clock model (io/syncbox/box_clock_model):
// each event's host time on the session's log clock (ClockSource::kSimulated).
using HostOfBox = std::function<std::int64_t(std::int64_t box_ns)>;
constexpr std::int64_t kSimHostUncertaintyNs = 60'000;
std::vector<std::pair<std::int64_t, SyncEvent>> decode_sync_box_bytes(const std::vector<BoxBytes>& bytes, DecoderCounters* counters = nullptr,
                                                                      const HostOfBox& host_of_box_ns = {});

}  // namespace mvalign::sim
