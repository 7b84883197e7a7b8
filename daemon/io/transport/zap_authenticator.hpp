// Who may connect to a CURVE server socket: the ZeroMQ authentication protocol (ZAP, RFC 27)
// answered on its own thread for every socket of one context. A client whose public key is on
// the allow-list connects, with its key (Z85) as the connection's User-Id, which a ROUTER reads
// back from each message (user_id_of) to decide what that client may command; any other key is
// refused during the handshake, counted and logged with the key and its address. An empty list
// lets in every client that knows the server's public key (CURVE's own rule without ZAP).
// Plain (NULL mechanism) sockets are not asked about: ZeroMQ consults ZAP only for them when
// they set a ZAP domain, which ours do not.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <thread>
#include <zmq.hpp>

#include "core/status.hpp"

namespace mvalign::transport {

struct Refusal {
  std::string key_z85, address;  // the client's public key, its peer address
};

class ZapAuthenticator {
 public:
  // Binds the handler in `ctx` (before any CURVE server socket binds). Keys are Z85 (40 chars).
  static Result<std::unique_ptr<ZapAuthenticator>> start(zmq::context_t& ctx, std::set<std::string> allowed_z85);
  ~ZapAuthenticator();  // stops the thread, closes its socket (before the context goes)
  ZapAuthenticator(const ZapAuthenticator&) = delete;
  ZapAuthenticator& operator=(const ZapAuthenticator&) = delete;

  std::uint64_t accepted() const { return accepted_; }
  std::uint64_t refused() const { return refused_; }
  Refusal last_refusal() const;

 private:
  ZapAuthenticator(zmq::socket_t socket, std::set<std::string> allowed);
  void serve();
  bool allows(const std::string& key_z85) const { return allowed_.empty() || allowed_.count(key_z85) > 0; }

  zmq::socket_t socket_;
  std::set<std::string> allowed_;
  std::atomic<bool> stop_{false};
  std::atomic<std::uint64_t> accepted_{0}, refused_{0};
  mutable std::mutex mutex_;
  Refusal last_;
  std::set<std::string> logged_;  // keys already logged (each refused key is logged once)
  std::thread thread_;
};

// The User-Id ZAP gave the connection a message came on (a client key in Z85); empty without.
std::string user_id_of(const zmq::message_t& message);

}  // namespace mvalign::transport
