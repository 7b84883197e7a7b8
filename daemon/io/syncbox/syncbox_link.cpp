#include "io/syncbox/syncbox_link.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace mvalign {
namespace {

const char* code_name(std::uint8_t code) {
  static const char* names[] = {"ok", "checksum", "frame too long", "framing", "unknown type", "payload size", "argument out of range", "not while running"};
  return code < sizeof names / sizeof *names ? names[code] : "unknown code";
}

std::string request_name(const std::string& where, std::uint8_t type) {
  char b[48];
  std::snprintf(b, sizeof b, ": request 0x%02x", type);
  return where + b;
}

}  // namespace

Status SyncBoxLinkOptions::check() const {
  for (const TriggerOutput& o : outputs) {
    const std::string at = "syncbox.outputs[" + std::to_string(o.output) + "]";
    if (o.output < 0 || o.output > 255) return invalid_argument(at + ": output must be 0..255");
    if (o.mode == TriggerOutput::Mode::kFollow && (o.mul < 1 || o.div < 1 || o.mul > 65535 || o.div > 65535))
      return invalid_argument(at + ": mul and div must be 1..65535");
    if (o.mode == TriggerOutput::Mode::kFree && !(o.rate_hz > 0)) return invalid_argument(at + ": rate_hz must be > 0");
    if (!(o.pulse_s > 0)) return invalid_argument(at + ": pulse_s must be > 0");
  }
  if (!(ping_interval_s > 0) || !(reply_timeout_s > 0)) return invalid_argument("syncbox: ping_interval_s and reply_timeout_s must be > 0");
  return Status::ok();
}

SyncBoxLink::SyncBoxLink(ByteTransport* transport, SyncBoxLinkOptions options, HostClock now, ClockSource host_clock)
    : transport_(transport), options_(std::move(options)), now_(std::move(now)), host_clock_(host_clock), clock_(options_.clock) {}

Status SyncBoxLink::send(std::uint8_t type, const std::uint8_t* payload, std::uint8_t n) {
  std::uint8_t frame[SB_MAX_FRAME];
  const std::size_t size = sb_frame_write(type, seq_++, payload, n, frame);
  return transport_->write({frame, size}, static_cast<int>(options_.reply_timeout_s * 1000));
}

Status SyncBoxLink::read_some(int timeout_ms, std::vector<BoxMessage>* messages) {
  std::uint8_t buf[4096];
  auto n = transport_->read(buf, timeout_ms);
  if (!n) return n.status();
  for (BoxMessage& m : decoder_.feed({buf, *n})) messages->push_back(std::move(m));
  return Status::ok();
}

Status SyncBoxLink::request(std::uint8_t type, const std::uint8_t* payload, std::uint8_t n, std::uint8_t answer_type, BoxMessage* answer) {
  MVALIGN_RETURN_IF_ERROR(send(type, payload, n));
  const std::int64_t deadline = now_() + static_cast<std::int64_t>(options_.reply_timeout_s * 1e9);
  const std::string what = request_name(transport_->describe(), type);
  while (now_() < deadline) {
    std::vector<BoxMessage> got;
    MVALIGN_RETURN_IF_ERROR(read_some(20, &got));
    for (const BoxMessage& m : got) {
      if (m.type == SB_EDGES) early_edges_.insert(early_edges_.end(), m.edges.begin(), m.edges.end());
      if (m.type == SB_ERROR) ++box_errors_;
      if (m.type == answer_type || (m.type == SB_ACK && m.ack.type == type)) {
        if (m.type == SB_ACK && m.ack.code != SB_OK) return {ErrorCode::kFailedPrecondition, what + " refused by the box: " + code_name(m.ack.code)};
        *answer = m;
        return Status::ok();
      }
    }
  }
  return {ErrorCode::kIo, what + ": no answer within " + std::to_string(options_.reply_timeout_s) + " s"};
}

Status SyncBoxLink::start() {
  MVALIGN_RETURN_IF_ERROR(options_.check());
  BoxMessage answer;
  MVALIGN_RETURN_IF_ERROR(request(SB_HELLO, nullptr, 0, SB_HELLO_REPLY, &answer));
  if (answer.type != SB_HELLO_REPLY) return {ErrorCode::kUnsupported, transport_->describe() + ": HELLO not answered with HELLO_REPLY"};
  hello_ = answer.hello;
  if (hello_.protocol_version != SB_PROTOCOL_VERSION)
    return {ErrorCode::kUnsupported, transport_->describe() + ": the box speaks protocol version " + std::to_string(hello_.protocol_version) +
                                         ", this host " + std::to_string(SB_PROTOCOL_VERSION) + ": update one of them"};
  if (hello_.timer_hz == 0) return {ErrorCode::kParse, transport_->describe() + ": the box says its clock runs at 0 Hz"};
  MVALIGN_RETURN_IF_ERROR(request(SB_STOP, nullptr, 0, SB_ACK, &answer));  // a box left running by an earlier host
  const double hz = hello_.timer_hz;
  for (const TriggerOutput& o : options_.outputs) {
    sb_output_config c{};
    c.output = static_cast<std::uint8_t>(o.output);
    c.mode = o.mode == TriggerOutput::Mode::kFollow ? SB_OUTPUT_FOLLOW : o.mode == TriggerOutput::Mode::kFree ? SB_OUTPUT_FREE : SB_OUTPUT_OFF;
    c.input = static_cast<std::uint8_t>(o.input);
    c.mul = static_cast<std::uint16_t>(o.mul);
    c.div = static_cast<std::uint16_t>(o.div);
    c.phase_ticks = static_cast<std::int32_t>(std::llround(o.phase_s * hz));
    c.pulse_ticks = static_cast<std::uint32_t>(std::llround(o.pulse_s * hz));
    c.period_ticks = o.mode == TriggerOutput::Mode::kFree ? static_cast<std::uint32_t>(std::llround(hz / o.rate_hz)) : 0;
    std::uint8_t p[SB_OUTPUT_CONFIG_BYTES];
    MVALIGN_RETURN_IF_ERROR(request(SB_CONFIGURE, p, static_cast<std::uint8_t>(sb_pack_output_config(&c, p)), SB_ACK, &answer)
                                .with_context("output " + std::to_string(o.output)));
  }
  if (options_.led_output >= 0) {
    const sb_led_config led{1, static_cast<std::uint8_t>(options_.led_output)};
    std::uint8_t p[SB_LED_CONFIG_BYTES];
    MVALIGN_RETURN_IF_ERROR(request(SB_SET_LED, p, static_cast<std::uint8_t>(sb_pack_led_config(&led, p)), SB_ACK, &answer));
  }
  decoder_.restart();
  early_edges_.clear();
  clock_.reset();
  MVALIGN_RETURN_IF_ERROR(request(SB_START, nullptr, 0, SB_ACK, &answer));
  // A first round trip before any edge leaves: every event has a host time.
  MVALIGN_RETURN_IF_ERROR(ping());
  std::vector<SyncEvent> none;
  const std::int64_t deadline = now_() + static_cast<std::int64_t>(options_.reply_timeout_s * 1e9);
  while (!clock_.ready() && now_() < deadline) MVALIGN_RETURN_IF_ERROR(poll(20, &none));
  if (!clock_.ready()) return {ErrorCode::kIo, transport_->describe() + ": no PONG within " + std::to_string(options_.reply_timeout_s) + " s"};
  return Status::ok();
}

Status SyncBoxLink::ping() {
  const sb_ping p{++ping_id_};
  std::uint8_t bytes[SB_PING_BYTES];
  ping_sent_ns_ = now_();
  ping_outstanding_ = true;
  next_ping_ns_ = ping_sent_ns_ + static_cast<std::int64_t>(options_.ping_interval_s * 1e9);
  return send(SB_PING, bytes, static_cast<std::uint8_t>(sb_pack_ping(&p, bytes)));
}

SyncEvent SyncBoxLink::event_of(const BoxEdge& e) const {
  SyncEvent s;
  s.channel = e.channel;
  s.rising = e.rising;
  s.counter = e.counter;
  s.t_ns = e.box_ns;
  s.box_id = hello_.box_id;
  if (auto h = clock_.host_of(e.box_ns)) {
    s.host_t_ns = h->host_ns;
    s.host_uncertainty_ns = h->uncertainty_ns;
    s.host_clock = host_clock_;
  }
  return s;
}

void SyncBoxLink::take(const BoxMessage& m, std::vector<SyncEvent>* out) {
  switch (m.type) {
    case SB_EDGES:
      for (const BoxEdge& e : m.edges) out->push_back(event_of(e));
      break;
    case SB_PONG:
      if (ping_outstanding_ && m.pong.ping_id == ping_id_) {
        ping_outstanding_ = false;
        clock_.add({ping_sent_ns_, now_(), decoder_.box_ns_of(m.pong.rx_ticks), decoder_.box_ns_of(m.pong.tx_ticks)});
      }
      break;
    case SB_STATUS: status_ = m.status; break;
    case SB_ERROR: ++box_errors_; break;
    default: break;
  }
}

Status SyncBoxLink::poll(int timeout_ms, std::vector<SyncEvent>* out) {
  for (const BoxEdge& e : early_edges_) out->push_back(event_of(e));
  early_edges_.clear();
  const std::int64_t now = now_();
  // A pong that never came is given up on (lost on the way: the next ping is a new sample).
  if (now >= next_ping_ns_) MVALIGN_RETURN_IF_ERROR(ping());
  // Rounded up: a ping due in under a millisecond must not make this a busy loop.
  const int until_ping_ms = static_cast<int>(std::max<std::int64_t>(1, (next_ping_ns_ - now + 999'999) / 1'000'000));
  std::vector<BoxMessage> got;
  MVALIGN_RETURN_IF_ERROR(read_some(std::min(timeout_ms, until_ping_ms), &got));
  for (const BoxMessage& m : got) take(m, out);
  return Status::ok();
}

Status SyncBoxLink::stop() {
  BoxMessage answer;
  return request(SB_STOP, nullptr, 0, SB_ACK, &answer);
}

}  // namespace mvalign
