#include "io/transport/input_hub.hpp"

#include <atomic>
#include <cmath>

#include "io/wire/envelope_codec.hpp"

namespace mvalign::transport {

std::optional<double> ClockWatch::on(std::int64_t sender_ns) {
  std::optional<double> jump;
  if (last_ns_ != 0) {
    const double step_s = (sender_ns - last_ns_) * 1e-9;
    if (typical_s_ > 0 && std::abs(step_s - typical_s_) > 0.5 + 10 * typical_s_) jump = step_s - typical_s_;
    else typical_s_ = typical_s_ > 0 ? 0.95 * typical_s_ + 0.05 * step_s : step_s;
  }
  last_ns_ = sender_ns;
  return jump;
}

Result<InputHub> InputHub::open(zmq::context_t& ctx, const std::vector<std::string>& endpoints, const Options& options, Note note) {
  InputHub hub;
  hub.note_ = std::move(note);
  hub.gate_ = InputGate(options.limits);
  for (const std::string& e : endpoints) {
    try {
      zmq::socket_t s(ctx, zmq::socket_type::sub);
      s.set(zmq::sockopt::rcvhwm, options.receive_hwm);
      s.set(zmq::sockopt::maxmsgsize, static_cast<std::int64_t>(options.max_message_bytes));
      s.set(zmq::sockopt::linger, 0);
      static std::atomic<int> monitors{0};
      const std::string events = "inproc://mvalign-input-events-" + std::to_string(monitors++);
      if (zmq_socket_monitor(s.handle(), events.c_str(), ZMQ_EVENT_DISCONNECTED) != 0) throw zmq::error_t();
      zmq::socket_t watch(ctx, zmq::socket_type::pair);
      watch.set(zmq::sockopt::linger, 0);
      watch.connect(events);
      s.connect(e);
      s.set(zmq::sockopt::subscribe, "");
      hub.sockets_.push_back(std::move(s));
      hub.connection_events_.push_back(std::move(watch));
    } catch (const zmq::error_t& err) {
      return Status(ErrorCode::kIo, "input " + e + ": " + err.what());
    }
  }
  return hub;
}

void InputHub::append_poll_items(std::vector<zmq::pollitem_t>* items) {
  for (auto& s : sockets_) items->push_back({s.handle(), 0, ZMQ_POLLIN, 0});
}

bool receive_multipart(zmq::socket_t& s, std::vector<zmq::message_t>* parts) {
  zmq::message_t m;
  if (!s.recv(m, zmq::recv_flags::dontwait)) return false;
  parts->push_back(std::move(m));
  // The rest of a multipart message is already here (ZeroMQ delivers it whole); beyond 8 parts
  // it is no message of ours, and the remainder is read and dropped.
  while (parts->back().more()) {
    zmq::message_t next;
    if (!s.recv(next, zmq::recv_flags::none)) break;
    if (parts->size() < 8) parts->push_back(std::move(next));
  }
  return true;
}

void InputHub::check_connections() {
  for (zmq::socket_t& watch : connection_events_) {
    for (std::vector<zmq::message_t> parts; receive_multipart(watch, &parts); parts.clear())
      if (parts.size() == 2)
        note_("input connections dropped", parts[1].to_string() + ": its publisher went away, or sent a message over inputs.max_message_bytes");
  }
}

std::size_t InputHub::drain(std::size_t i, std::int64_t now_ns, std::size_t max, const Deliver& deliver) {
  std::size_t n = 0;
  for (std::vector<zmq::message_t> parts; n < max && receive_multipart(sockets_[i], &parts); parts.clear(), ++n) take(parts, now_ns, deliver);
  return n;
}

void InputHub::take(const std::vector<zmq::message_t>& parts, std::int64_t now_ns, const Deliver& deliver) {
  // [topic, Envelope] or a bare Envelope.
  const zmq::message_t& body = parts.back();
  const std::span<const std::uint8_t> bytes(static_cast<const std::uint8_t*>(body.data()), body.size());
  const std::string topic = parts.size() == 2 ? parts[0].to_string() : "";
  Result<Message> m = parts.size() <= 2 ? wire::decode(bytes) : Result<Message>(parse_error(std::to_string(parts.size()) + " message parts, expected [topic, Envelope]"));
  if (!m) {
    monitors_[static_cast<std::size_t>(input_stream_of_topic(topic))].on_rejected();
    note_("rejected buffers", "on '" + topic + "': " + m.status().message());
    return;
  }
  InputStream stream;
  if (!input_stream_of(m->payload, &stream)) {
    deliver(Delivery{*m, bytes, std::nullopt});
    return;
  }
  const auto k = static_cast<std::size_t>(stream);
  if (auto why = gate_.refuse_source(stream, m->header.source, now_ns)) {
    monitors_[k].on_rejected();
    note_("inputs refused", *why);
    return;
  }
  const Arrival a = monitors_[k].on_message(m->header.source, m->header.seq, now_ns);
  if (a == Arrival::kDuplicate) return;
  if (a == Arrival::kRestart && m->header.seq < 16) gate_.restart(stream, m->header.source);  // not a stray message far from its numbers
  if (a == Arrival::kRestart) note_("publisher restarted", "'" + m->header.source + "', sequence back to " + std::to_string(m->header.seq));
  if (auto why = gate_.refuse_content(stream, *m, now_ns)) {
    monitors_[k].on_rejected();
    note_("implausible inputs", "from '" + m->header.source + "': " + *why);
    return;
  }
  if (auto jump = clocks_[k].on(m->header.t_ns)) note_("sender clock jumped", "'" + m->header.source + "' by " + std::to_string(*jump) + " s");
  deliver(Delivery{*m, bytes, stream});
}

std::vector<StreamStats> InputHub::stats(std::int64_t now_ns, double stall_s) const {
  std::vector<StreamStats> out;
  for (const StreamMonitor& m : monitors_) out.push_back(m.stats(now_ns, stall_s));
  return out;
}

void InputHub::close() {
  for (auto& s : sockets_) s.close();
  for (auto& s : connection_events_) s.close();
}

}  // namespace mvalign::transport
