// The transport module: stream monitors book gaps, duplicates and restarts; the input hub refuses
// bad buffers by name and hands on what is new; a publisher numbers each payload kind, and one
// that keeps all waits for its subscriber instead of dropping.
#include <gtest/gtest.h>

#include <thread>

#include "io/transport/input_hub.hpp"
#include "io/transport/publisher.hpp"
#include "io/transport/topics.hpp"
#include "io/wire/envelope_codec.hpp"

namespace mvalign::transport {
namespace {

TEST(StreamMonitor, CountsGapsDuplicatesReordersAndRestarts) {
  StreamMonitor m("keypoints");
  EXPECT_EQ(m.on_message("det", 10, 1), Arrival::kNew);
  EXPECT_EQ(m.on_message("det", 11, 2), Arrival::kNew);
  EXPECT_EQ(m.on_message("det", 11, 3), Arrival::kDuplicate);
  EXPECT_EQ(m.on_message("det", 14, 4), Arrival::kNew);        // 12, 13 missing
  EXPECT_EQ(m.on_message("det", 12, 5), Arrival::kReordered);  // late: no longer dropped
  EXPECT_EQ(m.on_message("det", 0, 6), Arrival::kRestart);
  EXPECT_EQ(m.on_message("other", 500, 7), Arrival::kNew);     // sources are counted apart
  const StreamStats s = m.stats(7, 1.0);
  EXPECT_EQ(s.received, 6u);
  EXPECT_EQ(s.dropped, 1u);
  EXPECT_EQ(s.duplicated, 1u);
  EXPECT_EQ(s.reordered, 1u);
  EXPECT_EQ(m.restarts(), 1u);
  EXPECT_FALSE(m.stalled(7, 1.0));
  EXPECT_TRUE(m.stalled(7 + 2'000'000'000, 1.0));
}

TEST(Topics, EveryPayloadHasItsTopicAndInputsTheirStream) {
  InputStream s;
  EXPECT_STREQ(topic_of(Payload(VideoFrame{})), kVideoTopic);
  EXPECT_STREQ(topic_of(Payload(DaemonStatus{})), kStatusTopic);
  ASSERT_TRUE(input_stream_of(Payload(SyncEvent{}), &s));
  EXPECT_EQ(s, InputStream::kSync);
  EXPECT_FALSE(input_stream_of(Payload(AlignmentResult{}), &s));
  EXPECT_EQ(input_stream_of_topic(kMocapTopic), InputStream::kMocap);
  EXPECT_EQ(input_stream_of_topic("/nonsense"), InputStream::kKeypoints);
}

std::vector<zmq::message_t> parts_of(const std::string& topic, const std::string& body) {
  std::vector<zmq::message_t> parts;
  parts.emplace_back(topic.data(), topic.size());
  parts.emplace_back(body.data(), body.size());
  return parts;
}

TEST(InputHub, RefusesBadBuffersByNameAndDropsDuplicates) {
  std::vector<std::string> notes;
  zmq::context_t ctx(1);
  Result<InputHub> hub = InputHub::open(ctx, {}, {.receive_hwm = 10}, [&](const std::string& kind, const std::string& detail) { notes.push_back(kind + ": " + detail); });
  ASSERT_TRUE(hub);
  int delivered = 0;
  auto count = [&](const Delivery& d) { delivered += d.stream.has_value(); };
  KeypointFrame k;
  for (auto& kp : k.persons.emplace_back().keypoints) kp = {1, 2, 0.5f};
  const std::string good = wire::encode(Message{{7, 100, ClockSource::kHostMonotonic, "det"}, k});
  hub->take(parts_of(kKeypointsTopic, good), 1, count);
  hub->take(parts_of(kKeypointsTopic, good), 2, count);  // the same again: a duplicate
  hub->take(parts_of(kMocapTopic, good.substr(0, good.size() / 2)), 3, count);
  EXPECT_EQ(delivered, 1);
  EXPECT_EQ(hub->monitor(InputStream::kKeypoints).stats(3, 1).duplicated, 1u);
  EXPECT_EQ(hub->monitor(InputStream::kMocap).stats(3, 1).rejected, 1u);
  ASSERT_EQ(notes.size(), 1u);
  EXPECT_NE(notes[0].find("rejected buffers: on '/mocap'"), std::string::npos) << notes[0];
}

TEST(Publisher, NumbersEachKindAndKeepsAllForItsSubscriber) {
  zmq::context_t ctx(1);
  Result<Publisher> pub = Publisher::open(ctx, {.endpoint = "inproc://transport-test", .send_hwm = 4, .keep_all = true}, "cam0");
  ASSERT_TRUE(pub) << pub.status().message();
  std::vector<std::string> notes;
  Result<InputHub> hub = InputHub::open(ctx, {"inproc://transport-test"}, {.receive_hwm = 1000}, [&](const std::string& k, const std::string&) { notes.push_back(k); });
  ASSERT_TRUE(hub);
  ASSERT_TRUE(pub->wait_for_subscriber(5));
  std::vector<std::uint64_t> video_seq;
  std::thread reader([&] {
    std::vector<zmq::pollitem_t> items;
    hub->append_poll_items(&items);
    for (int waited = 0; video_seq.size() < 50 && waited < 200; ++waited) {
      zmq::poll(items.data(), items.size(), std::chrono::milliseconds(20));
      hub->drain(0, monotonic_ns(), 1000, [&](const Delivery& d) {
        if (d.stream == InputStream::kVideo) video_seq.push_back(d.message.header.seq);
      });
    }
  });
  // 50 frames through a queue of 4: the publisher waits for room rather than drop.
  for (int i = 0; i < 50; ++i) ASSERT_FALSE(pub->publish(VideoFrame{.index = i}, monotonic_ns(), ClockSource::kHostMonotonic, 5.0).empty());
  EXPECT_FALSE(pub->publish(SyncEvent{}, 0, ClockSource::kHostMonotonic).empty());
  reader.join();
  ASSERT_EQ(video_seq.size(), 50u);
  for (std::size_t i = 0; i < video_seq.size(); ++i) EXPECT_EQ(video_seq[i], i);
  EXPECT_EQ(pub->dropped(), 0u);
  EXPECT_EQ(hub->monitor(InputStream::kVideo).stats(0, 1).dropped, 0u);
  pub->close();
  hub->close();
}

TEST(Publisher, NamesTheEndpointItCannotBind) {
  zmq::context_t ctx(1);
  Result<Publisher> a = Publisher::open(ctx, {.endpoint = "tcp://127.0.0.1:5679"}, "a");
  ASSERT_TRUE(a);
  Result<Publisher> b = Publisher::open(ctx, {.endpoint = "tcp://127.0.0.1:5679"}, "b");
  ASSERT_FALSE(b);
  EXPECT_NE(b.status().message().find("tcp://127.0.0.1:5679"), std::string::npos) << b.status().message();
  a->close();
}

}  // namespace
}  // namespace mvalign::transport
