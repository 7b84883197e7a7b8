// Who may connect and command: CURVE key files (refused when others can read the secret), and a
// ZAP handler that lets in the keys of its allow-list only, counts and names the others, and
// tells a ROUTER which key each message came with.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <thread>

#include "io/transport/curve_keys.hpp"
#include "io/transport/publisher.hpp"
#include "io/transport/zap_authenticator.hpp"

namespace mvalign::transport {
namespace {

namespace fs = std::filesystem;

fs::path scratch(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("mvalign-curve-" + std::to_string(getpid()) + "-" + name);
  fs::remove(p);
  return p;
}

TEST(CurveKeys, KeyFilesAreWrittenPrivateAndReadBack) {
  if (!zmq_has("curve")) GTEST_SKIP() << "libzmq without CURVE";
  const std::optional<CurveKeyPair> keys = new_key_pair();
  ASSERT_TRUE(keys);
  EXPECT_TRUE(is_z85_key(keys->public_z85));
  EXPECT_EQ(key_of_z85(keys->secret_z85).size(), 32u);
  EXPECT_EQ(z85_of(key_of_z85(keys->secret_z85)), keys->secret_z85);
  const fs::path p = scratch("pair.key");
  ASSERT_TRUE(write_key_file(p.string(), *keys));
  EXPECT_EQ(fs::status(p).permissions() & fs::perms::all, fs::perms::owner_read | fs::perms::owner_write);
  EXPECT_FALSE(write_key_file(p.string(), *keys)) << "an existing key file is never overwritten";
  Result<CurveKeyPair> back = read_key_file(p.string());
  ASSERT_TRUE(back) << back.status().message();
  EXPECT_EQ(back->public_z85, keys->public_z85);
  EXPECT_EQ(back->secret_z85, keys->secret_z85);
  chmod(p.c_str(), 0644);
  Result<CurveKeyPair> open_to_all = read_key_file(p.string());
  ASSERT_FALSE(open_to_all);
  EXPECT_NE(open_to_all.status().message().find("mode 0644"), std::string::npos) << open_to_all.status().message();
  EXPECT_NE(open_to_all.status().message().find(p.string()), std::string::npos);
  fs::remove(p);
  std::ofstream(p) << "secret-key = \"not a key\"\n";
  chmod(p.c_str(), 0600);
  Result<CurveKeyPair> bad = read_key_file(p.string());
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.status().message().find(":1: secret-key is not 40 Z85 characters"), std::string::npos) << bad.status().message();
  fs::remove(p);
  EXPECT_FALSE(read_key_file(p.string()));
}

// A SUB with `client` keys to a CURVE PUB: whether a message gets through within a second.
bool receives(zmq::context_t& ctx, const std::string& endpoint, const CurveKeyPair& server, const CurveKeyPair& client, Publisher& pub) {
  zmq::socket_t sub(ctx, zmq::socket_type::sub);
  sub.set(zmq::sockopt::linger, 0);
  sub.set(zmq::sockopt::curve_serverkey, server.public_z85);
  sub.set(zmq::sockopt::curve_publickey, client.public_z85);
  sub.set(zmq::sockopt::curve_secretkey, client.secret_z85);
  sub.set(zmq::sockopt::subscribe, "");
  sub.connect(endpoint);
  for (int i = 0; i < 20; ++i) {
    pub.publish(SyncEvent{}, 0, ClockSource::kHostMonotonic);
    zmq::message_t m;
    zmq::pollitem_t item{sub.handle(), 0, ZMQ_POLLIN, 0};
    if (zmq::poll(&item, 1, std::chrono::milliseconds(50)) > 0 && sub.recv(m, zmq::recv_flags::dontwait)) return true;
  }
  return false;
}

TEST(ZapAuthenticator, LetsInTheKeysOfItsListAndNamesTheOthers) {
  if (!zmq_has("curve")) GTEST_SKIP() << "libzmq without CURVE";
  const CurveKeyPair server = *new_key_pair(), friend_ = *new_key_pair(), stranger = *new_key_pair();
  zmq::context_t ctx(1);
  Result<std::unique_ptr<ZapAuthenticator>> zap = ZapAuthenticator::start(ctx, {friend_.public_z85});
  ASSERT_TRUE(zap) << zap.status().message();
  Result<Publisher> pub = Publisher::open(ctx, {.endpoint = "tcp://127.0.0.1:5691", .curve_secret = key_of_z85(server.secret_z85)}, "test");
  ASSERT_TRUE(pub) << pub.status().message();
  EXPECT_TRUE(receives(ctx, "tcp://127.0.0.1:5691", server, friend_, *pub));
  EXPECT_FALSE(receives(ctx, "tcp://127.0.0.1:5691", server, stranger, *pub));
  EXPECT_GE((*zap)->accepted(), 1u);
  EXPECT_GE((*zap)->refused(), 1u);
  EXPECT_EQ((*zap)->last_refusal().key_z85, stranger.public_z85);
  EXPECT_EQ((*zap)->last_refusal().address, "127.0.0.1");
  // Plain sockets of the same context are not asked about.
  Result<Publisher> plain = Publisher::open(ctx, {.endpoint = "inproc://plain"}, "plain");
  ASSERT_TRUE(plain);
  zmq::socket_t sub(ctx, zmq::socket_type::sub);
  sub.set(zmq::sockopt::linger, 0);
  sub.set(zmq::sockopt::subscribe, "");
  sub.connect("inproc://plain");
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  plain->publish(SyncEvent{}, 0, ClockSource::kHostMonotonic);
  zmq::message_t m;
  zmq::pollitem_t item{sub.handle(), 0, ZMQ_POLLIN, 0};
  EXPECT_GT(zmq::poll(&item, 1, std::chrono::milliseconds(1000)), 0);
  sub.close();
  pub->close();
  plain->close();
  zap->reset();
}

TEST(ZapAuthenticator, ARouterLearnsTheKeyOfEachMessage) {
  if (!zmq_has("curve")) GTEST_SKIP() << "libzmq without CURVE";
  const CurveKeyPair server = *new_key_pair(), client = *new_key_pair();
  zmq::context_t ctx(1);
  Result<std::unique_ptr<ZapAuthenticator>> zap = ZapAuthenticator::start(ctx, {});  // any key
  ASSERT_TRUE(zap);
  zmq::socket_t router(ctx, zmq::socket_type::router), dealer(ctx, zmq::socket_type::dealer);
  router.set(zmq::sockopt::linger, 0);
  dealer.set(zmq::sockopt::linger, 0);
  make_curve_server(router, key_of_z85(server.secret_z85));
  router.bind("tcp://127.0.0.1:5692");
  dealer.set(zmq::sockopt::curve_serverkey, server.public_z85);
  dealer.set(zmq::sockopt::curve_publickey, client.public_z85);
  dealer.set(zmq::sockopt::curve_secretkey, client.secret_z85);
  dealer.connect("tcp://127.0.0.1:5692");
  dealer.send(zmq::buffer(std::string_view("hello")));
  zmq::pollitem_t item{router.handle(), 0, ZMQ_POLLIN, 0};
  ASSERT_GT(zmq::poll(&item, 1, std::chrono::milliseconds(2000)), 0);
  zmq::message_t identity, body;
  ASSERT_TRUE(router.recv(identity));
  ASSERT_TRUE(router.recv(body));
  EXPECT_EQ(body.to_string(), "hello");
  EXPECT_EQ(user_id_of(body), client.public_z85);
  EXPECT_FALSE(ZapAuthenticator::start(ctx, {"short"}));
  router.close();
  dealer.close();
  zap->reset();
}

}  // namespace
}  // namespace mvalign::transport
