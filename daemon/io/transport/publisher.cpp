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

void make_curve_server(zmq::socket_t& s, const std::string& secret) {
  if (secret.empty()) return;
  s.set(zmq::sockopt::curve_server, true);
  s.set(zmq::sockopt::curve_secretkey, zmq::buffer(secret.data(), secret.size()));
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
    make_curve_server(p.socket_, o.curve_secret);
    if (o.bind) p.socket_.bind(o.endpoint);
    else p.socket_.connect(o.endpoint);
  } catch (const zmq::error_t& e) {
    return Status(ErrorCode::kIo, o.endpoint + ": " + e.what());
  }
  return p;
}

std::string Publisher::publish(const Payload& payload, std::int64_t t_ns, ClockSource clock, double wait_s) {
  std::uint64_t& seq = next_seq_[payload.index()];
  return sent_or_empty(wire::encode(Message{{seq++, t_ns, clock, source_}, payload}), topic_of(payload), wait_s);
}

std::string Publisher::publish_video(const VideoFrame& frame, std::span<const std::uint8_t> pixels, std::int64_t t_ns, ClockSource clock, double wait_s) {
  static const std::size_t kVideo = Payload(std::in_place_type<VideoFrame>).index();
  std::uint64_t& seq = next_seq_[kVideo];
  return sent_or_empty(wire::encode_video({seq++, t_ns, clock, source_}, frame, pixels), kVideoTopic, wait_s);
}

std::string Publisher::sent_or_empty(std::string bytes, std::string_view topic, double wait_s) {
  if (!send(topic, std::span(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()), wait_s)) bytes.clear();
  return bytes;
}

bool Publisher::send(std::string_view topic, std::span<const std::uint8_t> envelope, double wait_s, const std::atomic<bool>* stop) {
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::duration<double>(wait_s);
  for (;;) {
    // A multipart message is queued whole or not at all, so the second part cannot fail here.
    if (socket_.send(zmq::buffer(topic.data(), topic.size()), zmq::send_flags::sndmore | zmq::send_flags::dontwait)) {
      socket_.send(zmq::buffer(envelope.data(), envelope.size()), zmq::send_flags::none);
      ++sent_;
      return true;
    }
    if (!options_.keep_all || std::chrono::steady_clock::now() >= give_up || (stop && *stop)) break;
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
