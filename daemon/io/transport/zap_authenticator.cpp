#include "io/transport/zap_authenticator.hpp"

#include <chrono>
#include <cstdio>
#include <vector>

#include "io/transport/curve_keys.hpp"

namespace mvalign::transport {
namespace {

constexpr const char* kZapEndpoint = "inproc://zeromq.zap.01";  // fixed by RFC 27

// One ZAP request: version, request id, domain, address, routing id, mechanism, credentials...
bool receive_request(zmq::socket_t& s, std::vector<std::string>* frames) {
  frames->clear();
  zmq::message_t m;
  if (!s.recv(m, zmq::recv_flags::dontwait)) return false;
  frames->push_back(m.to_string());
  while (m.more()) {
    if (!s.recv(m, zmq::recv_flags::none)) break;
    if (frames->size() < 16) frames->push_back(m.to_string());
  }
  return true;
}

void reply(zmq::socket_t& s, const std::string& request_id, const char* code, const char* text, const std::string& user_id) {
  s.send(zmq::buffer(std::string_view("1.0")), zmq::send_flags::sndmore);
  s.send(zmq::buffer(request_id), zmq::send_flags::sndmore);
  s.send(zmq::buffer(std::string_view(code)), zmq::send_flags::sndmore);
  s.send(zmq::buffer(std::string_view(text)), zmq::send_flags::sndmore);
  s.send(zmq::buffer(user_id), zmq::send_flags::sndmore);
  s.send(zmq::buffer(std::string_view()), zmq::send_flags::none);  // no metadata
}

}  // namespace

std::string user_id_of(const zmq::message_t& message) {
  const char* id = zmq_msg_gets(const_cast<zmq_msg_t*>(message.handle()), "User-Id");
  return id ? id : "";
}

Result<std::unique_ptr<ZapAuthenticator>> ZapAuthenticator::start(zmq::context_t& ctx, std::set<std::string> allowed_z85) {
  for (const std::string& k : allowed_z85)
    if (!is_z85_key(k)) return invalid_argument("'" + k + "' is not a CURVE public key (40 Z85 characters)");
  try {
    zmq::socket_t s(ctx, zmq::socket_type::rep);
    s.set(zmq::sockopt::linger, 0);
    s.bind(kZapEndpoint);
    return std::unique_ptr<ZapAuthenticator>(new ZapAuthenticator(std::move(s), std::move(allowed_z85)));
  } catch (const zmq::error_t& e) {
    return Status(ErrorCode::kIo, std::string("ZAP handler ") + kZapEndpoint + ": " + e.what());
  }
}

ZapAuthenticator::ZapAuthenticator(zmq::socket_t socket, std::set<std::string> allowed)
    : socket_(std::move(socket)), allowed_(std::move(allowed)), thread_([this] { serve(); }) {}

ZapAuthenticator::~ZapAuthenticator() {
  stop_ = true;
  thread_.join();
}

Refusal ZapAuthenticator::last_refusal() const {
  std::lock_guard lock(mutex_);
  return last_;
}

void ZapAuthenticator::serve() {
  std::vector<std::string> f;
  while (!stop_) {
    zmq::pollitem_t item{socket_.handle(), 0, ZMQ_POLLIN, 0};
    if (zmq::poll(&item, 1, std::chrono::milliseconds(100)) <= 0) continue;
    if (!receive_request(socket_, &f)) continue;
    if (f.size() < 6) {  // not a ZAP request: answer so that the REP socket stays in step
      reply(socket_, f.size() > 1 ? f[1] : "", "500", "malformed ZAP request", "");
      continue;
    }
    const std::string& mechanism = f[5];
    const std::string key = mechanism == "CURVE" && f.size() >= 7 ? z85_of(f[6]) : "";
    if (f[0] == "1.0" && !key.empty() && allows(key)) {
      ++accepted_;
      reply(socket_, f[1], "200", "OK", key);
      continue;
    }
    ++refused_;
    {
      std::lock_guard lock(mutex_);
      last_ = {key.empty() ? "(" + mechanism + " without a key)" : key, f[3]};
      if (logged_.size() < 1024 && logged_.insert(last_.key_z85).second)
        std::fprintf(stderr, "mvalign: refused a client: key %s from %s is not in the allow-list\n", last_.key_z85.c_str(), last_.address.c_str());
    }
    reply(socket_, f[1], "400", "key not allowed", "");
  }
  socket_.close();
}

}  // namespace mvalign::transport
