#include "sim/session/sync_box_bytes.hpp"

#include "protocol/syncbox_protocol.h"

namespace mvalign::sim {
namespace {

constexpr std::int64_t kFlushNs = 5'000'000;  // the firmware's flush_ticks at 1 MHz: 5 ms

std::vector<std::uint8_t> frame_of(std::uint8_t type, std::uint16_t seq, const std::uint8_t* payload, std::size_t n) {
  std::vector<std::uint8_t> out(SB_MAX_FRAME);
  out.resize(sb_frame_write(type, seq, payload, static_cast<std::uint8_t>(n), out.data()));
  return out;
}

}  // namespace

std::vector<BoxBytes> sync_box_bytes(const std::vector<PlannedEdge>& edges) {
  std::vector<BoxBytes> out;
  std::uint16_t seq = 0;
  std::uint8_t payload[SB_MAX_PAYLOAD];
  const sb_hello_reply hello{SB_PROTOCOL_VERSION, 2, 0, 0, kSimBoxTimerHz, 0x000100, kSimBoxId};
  out.push_back({edges.empty() ? 0 : edges.front().log_ns, frame_of(SB_HELLO_REPLY, seq++, payload, sb_pack_hello_reply(&hello, payload))});
  std::vector<sb_edge> pending;
  std::int64_t first_log_ns = 0, first_box_ns = 0;
  auto send = [&](std::int64_t log_ns) {
    const sb_edges_header h{0, static_cast<std::uint8_t>(pending.size())};
    out.push_back({log_ns, frame_of(SB_EDGES, seq++, payload, sb_pack_edges(&h, pending.data(), payload))});
    pending.clear();
  };
  for (const PlannedEdge& p : edges) {
    // the box's rule: a full frame goes at once, a partial one once its oldest edge has waited 5 ms
    if (!pending.empty() && p.edge.t_ns >= first_box_ns + kFlushNs) send(first_log_ns + kFlushNs);
    if (pending.empty()) {
      first_log_ns = p.log_ns;
      first_box_ns = p.edge.t_ns;
    }
    pending.push_back({p.edge.channel, static_cast<std::uint8_t>(p.edge.rising ? SB_EDGE_RISING : 0), static_cast<std::uint32_t>(p.edge.counter),
                       static_cast<std::uint64_t>(p.edge.t_ns / (1'000'000'000 / kSimBoxTimerHz))});
    if (pending.size() == SB_MAX_EDGES_PER_FRAME) send(p.log_ns);
  }
  if (!pending.empty()) send(first_log_ns + kFlushNs);
  return out;
}

std::vector<std::pair<std::int64_t, SyncEvent>> decode_sync_box_bytes(const std::vector<BoxBytes>& bytes, DecoderCounters* counters,
                                                                      const HostOfBox& host_of_box_ns) {
  SyncBoxDecoder decoder;
  std::uint32_t box_id = 0;
  std::vector<std::pair<std::int64_t, SyncEvent>> out;
  for (const BoxBytes& b : bytes)
    for (const BoxMessage& m : decoder.feed(b.bytes)) {
      if (m.type == SB_HELLO_REPLY) box_id = m.hello.box_id;
      for (const BoxEdge& e : m.edges) {
        SyncEvent s{e.channel, e.rising, e.counter, e.box_ns};
        s.box_id = box_id;
        if (host_of_box_ns) {
          s.host_t_ns = host_of_box_ns(e.box_ns);
          s.host_uncertainty_ns = kSimHostUncertaintyNs;
          s.host_clock = ClockSource::kSimulated;
        }
        out.emplace_back(b.log_ns, s);
      }
    }
  if (counters) *counters = decoder.counters();
  return out;
}

}  // namespace mvalign::sim
