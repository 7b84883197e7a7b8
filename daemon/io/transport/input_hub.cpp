#include "io/transport/input_hub.hpp"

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

Result<InputHub> InputHub::open(zmq::context_t& ctx, const std::vector<std::string>& endpoints, int receive_hwm, Note note) {
  InputHub hub;
  hub.note_ = std::move(note);
  for (const std::string& e : endpoints) {
    try {
      zmq::socket_t s(ctx, zmq::socket_type::sub);
      s.set(zmq::sockopt::rcvhwm, receive_hwm);
      s.set(zmq::sockopt::linger, 0);
      s.connect(e);
      s.set(zmq::sockopt::subscribe, "");
      hub.sockets_.push_back(std::move(s));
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
  const Arrival a = monitors_[k].on_message(m->header.source, m->header.seq, now_ns);
  if (a == Arrival::kDuplicate) return;
  if (a == Arrival::kRestart) note_("publisher restarted", "'" + m->header.source + "', sequence back to " + std::to_string(m->header.seq));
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
}

}  // namespace mvalign::transport
