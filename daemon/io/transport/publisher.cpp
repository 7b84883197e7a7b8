#include "io/transport/publisher.hpp"

#include <chrono>

#include "io/transport/topics.hpp"
#include "io/wire/envelope_codec.hpp"

namespace mvalign::transport {

std::int64_t monotonic_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch()).count();
}
std::int64_t realtime_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch()).count();
}

Status PublisherOptions::check() const {
  if (endpoint.empty()) return invalid_argument("publisher endpoint is empty");
  if (send_hwm < 1) return invalid_argument(endpoint + ": send high-water mark must be >= 1");
  if (!curve_secret.empty() && curve_secret.size() != 32) return invalid_argument(endpoint + ": a CURVE secret key has 32 bytes");
  return Status::ok();
}

Result<Publisher> Publisher::open(zmq::context_t& ctx, const PublisherOptions& o, std::string source) {
  MVALIGN_RETURN_IF_ERROR(o.check());
  Publisher p;
  p.options_ = o;
  p.source_ = std::move(source);
  try {
    p.socket_ = zmq::socket_t(ctx, o.keep_all ? zmq::socket_type::xpub : zmq::socket_type::pub);
    if (o.keep_all) p.socket_.set(zmq::sockopt::xpub_nodrop, 1);
    p.socket_.set(zmq::sockopt::sndhwm, o.send_hwm);
    p.socket_.set(zmq::sockopt::linger, o.linger_ms);
    if (!o.curve_secret.empty()) {
      p.socket_.set(zmq::sockopt::curve_server, true);
      p.socket_.set(zmq::sockopt::curve_secretkey, zmq::buffer(o.curve_secret.data(), o.curve_secret.size()));
    }
    if (o.bind) p.socket_.bind(o.endpoint);
    else p.socket_.connect(o.endpoint);
  } catch (const zmq::error_t& e) {
    return Status(ErrorCode::kIo, o.endpoint + ": " + e.what());
  }
  return p;
}

std::string Publisher::publish(const Payload& payload, std::int64_t t_ns, ClockSource clock, double wait_s) {
  std::uint64_t& seq = next_seq_[payload.index()];
  std::string bytes = wire::encode(Message{{seq++, t_ns, clock, source_}, payload});
  if (!send(topic_of(payload), std::span(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()), wait_s)) bytes.clear();
  return bytes;
}

bool Publisher::send(std::string_view topic, std::span<const std::uint8_t> envelope, double wait_s) {
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::duration<double>(wait_s);
  for (;;) {
    // A multipart message is queued whole or not at all, so the second part cannot fail here.
    if (socket_.send(zmq::buffer(topic.data(), topic.size()), zmq::send_flags::sndmore | zmq::send_flags::dontwait)) {
      socket_.send(zmq::buffer(envelope.data(), envelope.size()), zmq::send_flags::none);
      ++sent_;
      return true;
    }
    if (!options_.keep_all || std::chrono::steady_clock::now() >= give_up) break;
    drain_subscriptions();
    zmq::pollitem_t item{socket_.handle(), 0, ZMQ_POLLOUT, 0};
    zmq::poll(&item, 1, std::chrono::milliseconds(20));
  }
  ++dropped_;
  return false;
}

bool Publisher::wait_for_subscriber(double seconds, const std::atomic<bool>* stop) {
  if (!options_.keep_all) return true;  // a PUB cannot tell
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < until && !(stop && *stop)) {
    zmq::pollitem_t item{socket_.handle(), 0, ZMQ_POLLIN, 0};
    zmq::poll(&item, 1, std::chrono::milliseconds(50));
    if (!(item.revents & ZMQ_POLLIN)) continue;
    zmq::message_t m;  // XPUB hands subscriptions over as messages starting with byte 1
    if (socket_.recv(m, zmq::recv_flags::dontwait) && m.size() > 0 && static_cast<const std::uint8_t*>(m.data())[0] == 1) return true;
  }
  return false;
}

void Publisher::drain_subscriptions() {
  zmq::message_t m;
  while (socket_.recv(m, zmq::recv_flags::dontwait)) {
  }
}

void Publisher::close() {
  if (socket_) socket_.close();
}

}  // namespace mvalign::transport
