#include "io/syncbox/syncbox_decoder.hpp"

#include <sstream>

namespace mvalign {

std::string DecoderCounters::describe() const {
  std::ostringstream s;
  s << frames << " frames, " << edges << " edges";
  if (bad()) s << "; bad frames: " << bad_crc << " checksum, " << too_long << " too long, " << bad_framing << " framing, "
               << bad_payload << " payload, " << unknown_type << " unknown type";
  if (seq_gaps) s << "; " << frames_lost << " frames lost in " << seq_gaps << " sequence gaps";
  if (edges_dropped_by_box) s << "; " << edges_dropped_by_box << " edges dropped by the box";
  if (counter_gaps) s << "; " << counter_gaps << " edges missing by their counters";
  return s.str();
}

void SyncBoxDecoder::restart() {
  seq_known_ = false;
  channels_ = {};
  sb_reader_init(&reader_);
}

std::int64_t SyncBoxDecoder::box_ns_of(std::uint64_t ticks) const {
  const std::uint64_t hz = timer_hz_ ? timer_hz_ : 1;
  return static_cast<std::int64_t>((ticks / hz) * 1'000'000'000ull + (ticks % hz) * 1'000'000'000ull / hz);
}

std::uint64_t SyncBoxDecoder::extend_counter(std::uint8_t channel, std::uint32_t low) {
  ChannelCount& c = channels_[channel];
  std::uint64_t full = (c.last & ~0xFFFFFFFFull) | low;
  if (c.seen && full < c.last && c.last - full > 0x80000000ull) full += 0x100000000ull;  // the box's counter wrapped
  if (c.seen && full > c.last + 1) counters_.counter_gaps += full - c.last - 1;
  c.seen = true;
  c.last = full;
  return full;
}

std::optional<BoxMessage> SyncBoxDecoder::decode(const sb_packet& p) {
  BoxMessage m;
  m.type = p.type;
  m.seq = p.seq;
  int r = SB_ERR_TYPE;
  switch (p.type) {
    case SB_HELLO_REPLY:
      r = sb_unpack_hello_reply(p.payload, p.length, &m.hello);
      if (r == SB_OK) timer_hz_ = m.hello.timer_hz;
      break;
    case SB_ACK: r = sb_unpack_ack(p.payload, p.length, &m.ack); break;
    case SB_PONG: r = sb_unpack_pong(p.payload, p.length, &m.pong); break;
    case SB_STATUS: r = sb_unpack_status(p.payload, p.length, &m.status); break;
    case SB_ERROR: r = sb_unpack_error(p.payload, p.length, &m.error); break;
    case SB_EDGES: {
      sb_edges_header h;
      std::array<sb_edge, SB_MAX_EDGES_PER_FRAME> e;
      r = sb_unpack_edges(p.payload, p.length, &h, e.data());
      if (r != SB_OK) break;
      m.edges_dropped_total = h.dropped_total;
      counters_.edges_dropped_by_box = h.dropped_total;
      for (int i = 0; i < h.count; ++i)
        m.edges.push_back({e[i].channel, (e[i].flags & SB_EDGE_RISING) != 0, extend_counter(e[i].channel, e[i].counter), box_ns_of(e[i].t_ticks)});
      counters_.edges += h.count;
      break;
    }
    default: break;
  }
  if (r == SB_ERR_TYPE) ++counters_.unknown_type;
  else if (r != SB_OK) ++counters_.bad_payload;
  if (r != SB_OK) return std::nullopt;
  return m;
}

std::vector<BoxMessage> SyncBoxDecoder::feed(std::span<const std::uint8_t> bytes) {
  std::vector<BoxMessage> out;
  const std::uint8_t* at = bytes.data();
  const std::uint8_t* end = at + bytes.size();
  sb_packet p;
  for (;;) {
    const int r = sb_reader_feed(&reader_, &at, end, &p);
    if (r < 0) break;
    if (r != SB_OK) {
      if (r == SB_ERR_CRC) ++counters_.bad_crc;
      else if (r == SB_ERR_TOO_LONG) ++counters_.too_long;
      else ++counters_.bad_framing;
      continue;
    }
    ++counters_.frames;
    if (seq_known_ && p.seq != next_seq_) {
      ++counters_.seq_gaps;
      counters_.frames_lost += static_cast<std::uint16_t>(p.seq - next_seq_);
    }
    seq_known_ = true;
    next_seq_ = static_cast<std::uint16_t>(p.seq + 1);
    if (auto m = decode(p)) out.push_back(std::move(*m));
  }
  return out;
}

}  // namespace mvalign
