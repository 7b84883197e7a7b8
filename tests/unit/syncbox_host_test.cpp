// The sync box's host side: the clock model over a simulated hour, the decoder on the box's
// own bytes, and the link against the firmware core itself behind a socket (a soft box).
#include <gtest/gtest.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <numeric>
#include <random>
#include <thread>

#include "host/soft_board.h"
#include "io/syncbox/box_clock_model.hpp"
#include "io/syncbox/syncbox_decoder.hpp"
#include "io/syncbox/syncbox_link.hpp"
#include "io/transport/publisher.hpp"
#include "sim/session/sync_box_bytes.hpp"

namespace mvalign {
namespace {

double percentile(std::vector<double> v, double p) {
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(p * static_cast<double>(v.size() - 1))];
}

// The box's clock against the host's and the link between them: a drift, a wander (a crystal
// warming and cooling), how often the host pings, each direction's latency, and how many round
// trips wait behind other traffic.
struct ClockScenario {
  const char* name;
  double drift_ppm, wander_ppm, wander_period_s;
  double ping_every_s;
  double up_mean_s, down_mean_s;   // exponential, above a 50 us floor
  double queued_share, queued_s;
  double bound_p99_us, bound_max_us; // what the test holds the model to
};

struct ClockResult {
  double p99_us, max_us, coverage, drift_ppm;
};

ClockResult run_clock_scenario(const ClockScenario& c) {
  const double offset_s = 1234.5;
  auto host_s = [&](double box_s) {  // host = box x (1 + drift) + offset, the drift wandering
    const double wander = c.wander_ppm * 1e-6 * c.wander_period_s / (2 * M_PI) * (1 - std::cos(2 * M_PI * box_s / c.wander_period_s));
    return offset_s + box_s * (1 + c.drift_ppm * 1e-6) - wander;
  };
  BoxClockModel model;
  std::mt19937 rng(7);
  std::exponential_distribution<double> up(1 / c.up_mean_s), down(1 / c.down_mean_s);
  std::uniform_real_distribution<double> held(5e-6, 40e-6), u(0, 1);
  std::vector<double> errors_us, covered;
  auto ns = [](double s) { return static_cast<std::int64_t>(std::llround(s * 1e9)); };
  for (double box_rx = 0.1; box_rx < 3600; box_rx += c.ping_every_s) {
    const double d_up = 50e-6 + up(rng), d_down = 50e-6 + down(rng) + (u(rng) < c.queued_share ? c.queued_s : 0);
    const double box_tx = box_rx + held(rng);
    EXPECT_TRUE(model.add({ns(host_s(box_rx) - d_up), ns(host_s(box_tx) + d_down), ns(box_rx), ns(box_tx)}));
    if (box_rx < 30) continue;
    // an edge between this ping and the next: the model extrapolates up to a ping interval
    const double edge_box = box_rx + u(rng) * c.ping_every_s;
    const auto h = model.host_of(ns(edge_box));
    EXPECT_TRUE(h);
    if (!h) continue;
    const double error_ns = static_cast<double>(h->host_ns) - host_s(edge_box) * 1e9;
    errors_us.push_back(std::abs(error_ns) / 1000);
    covered.push_back(std::abs(error_ns) <= 3.0 * static_cast<double>(h->uncertainty_ns) ? 1 : 0);
  }
  return {percentile(errors_us, 0.99), percentile(errors_us, 1.0),
          std::accumulate(covered.begin(), covered.end(), 0.0) / static_cast<double>(covered.size()), model.drift_ppm()};
}

TEST(BoxClockModel, FollowsADriftingBoxOverAnHourToMicroseconds) {
  const ClockScenario scenarios[] = {
      // USB to a nearby host: 30 ppm fast, +-2 ppm over 20 minutes, a ping a second, 5 % queued 5 ms
      {"USB, 1 ping/s", -30, 2, 1200, 1.0, 150e-6, 400e-6, 0.05, 0.005, 100, 150},
      // a busier, slower link: 80 ppm slow, +-5 ppm over 10 minutes, a ping every 2 s, 1 ms each way, 20 % queued 20 ms
      {"slow link, 1 ping/2 s", 80, 5, 600, 2.0, 1e-3, 1e-3, 0.20, 0.020, 500, 700},
  };
  for (const ClockScenario& c : scenarios) {
    const ClockResult r = run_clock_scenario(c);
    std::printf("box clock model over an hour, %s (drift %+.0f ppm, +-%.0f ppm wander): p99 %.1f us, max %.1f us, within 3 sigma %.1f %%, "
                "drift found %+.2f ppm\n", c.name, c.drift_ppm, c.wander_ppm, r.p99_us, r.max_us, 100 * r.coverage, r.drift_ppm);
    EXPECT_LT(r.p99_us, c.bound_p99_us) << c.name;
    EXPECT_LT(r.max_us, c.bound_max_us) << c.name;
    EXPECT_GT(r.coverage, 0.95) << c.name << ": the stated uncertainty covers the error";
    EXPECT_NEAR(r.drift_ppm, c.drift_ppm, c.wander_ppm + 1) << c.name << ": the drift found is the recent one, within the wander";
  }
}

TEST(BoxClockModel, RefusesImpossibleRoundTripsAndStartsAgainWhenTheBoxDoes) {
  BoxClockModel model;
  EXPECT_FALSE(model.add({2000, 1000, 0, 10}));         // came back before it left
  EXPECT_FALSE(model.add({0, 1000, 10, 5}));            // the box sent before it received
  EXPECT_FALSE(model.add({0, 200'000'000, 10, 20}));    // 100 ms half-width: useless
  EXPECT_FALSE(model.ready());
  EXPECT_TRUE(model.add({1'000'000, 1'400'000, 5'000'000'000, 5'000'010'000}));
  ASSERT_TRUE(model.ready());
  EXPECT_NEAR(static_cast<double>(model.host_of(5'000'005'000)->host_ns), 1'200'000, 1000);
  EXPECT_TRUE(model.add({9'000'000, 9'400'000, 1'000'000, 1'010'000}));  // the box's clock went back: a restart
  EXPECT_EQ(model.samples(), 1u);
}

// ---- the decoder on bytes from the firmware core ---------------------------------------------

std::vector<std::uint8_t> frame(std::uint8_t type, std::uint16_t seq, const std::vector<std::uint8_t>& payload) {
  std::vector<std::uint8_t> out(SB_MAX_FRAME);
  out.resize(sb_frame_write(type, seq, payload.data(), static_cast<std::uint8_t>(payload.size()), out.data()));
  return out;
}

std::vector<std::uint8_t> edges_frame(std::uint16_t seq, const std::vector<sb_edge>& edges, std::uint32_t dropped) {
  std::vector<std::uint8_t> p(SB_MAX_PAYLOAD);
  const sb_edges_header h{dropped, static_cast<std::uint8_t>(edges.size())};
  p.resize(sb_pack_edges(&h, edges.data(), p.data()));
  return frame(SB_EDGES, seq, p);
}

TEST(SyncBoxDecoder, ExtendsCountersAcrossWrapsAndCountsWhatIsLost) {
  SyncBoxDecoder d;
  d.set_timer_hz(72'000'000);  // a 72 MHz timer: ticks to ns not a whole number
  std::vector<std::uint8_t> bytes;
  auto add = [&](const std::vector<std::uint8_t>& f) { bytes.insert(bytes.end(), f.begin(), f.end()); };
  add(edges_frame(0, {{1, SB_EDGE_RISING, 0xFFFFFFFEu, 72'000'000ull * 3600}, {1, SB_EDGE_RISING, 0xFFFFFFFFu, 72'000'000ull * 3600 + 720'000}}, 0));
  add(edges_frame(1, {{1, SB_EDGE_RISING, 0x00000000u, 72'000'000ull * 3600 + 1'440'000}}, 0));
  add(edges_frame(3, {{1, SB_EDGE_RISING, 0x00000003u, 1}}, 2));  // frame 2 lost; 2 edges missing, both dropped by the box
  add({0x11, 0x22, 0x33, 0x00});                                     // garbage
  std::vector<std::uint8_t> bad = edges_frame(4, {{0, 0, 5, 5}}, 2);
  bad[5] ^= 0x40;
  add(bad);
  const auto messages = d.feed(bytes);
  ASSERT_EQ(messages.size(), 3u);
  EXPECT_EQ(messages[1].edges[0].counter, 0x100000000ull) << "the 32-bit counter wrapped";
  EXPECT_EQ(messages[0].edges[0].box_ns, 3600'000'000'000LL);
  EXPECT_EQ(messages[0].edges[1].box_ns, 3600'010'000'000LL);
  EXPECT_EQ(messages[2].edges[0].counter, 0x100000003ull);
  const DecoderCounters& c = d.counters();
  EXPECT_EQ(c.seq_gaps, 1u);
  EXPECT_EQ(c.frames_lost, 1u);
  EXPECT_EQ(c.counter_gaps, 2u);
  EXPECT_EQ(c.edges_dropped_by_box, 2u);
  EXPECT_EQ(c.bad(), 2u) << c.describe();
  EXPECT_NE(c.describe().find("frames lost"), std::string::npos);
}

// ---- the link against the firmware core in a thread behind a socket ---------------------------

// The firmware core on the simulated board (firmware/host/soft_board.h) in a thread: a 100 Hz
// mocap sync 40 ppm fast on input 0, the box's clock CLOCK_MONOTONIC 5 s behind.
class SoftBox {
 public:
  explicit SoftBox(int fd) : fd_(fd) {
    const soft_board_options o{100.0, 40.0, 0x5B0C, transport::monotonic_ns() - 5'000'000'000LL};
    soft_board_init(&board_, &o);
    thread_ = std::thread([this] {
      while (!stop_ && !unplug) {
        if (garbage_bursts > 0) {
          board_.garbage_bursts += static_cast<std::uint32_t>(garbage_bursts.exchange(0));
        }
        if (soft_board_step(&board_, fd_) != 0) break;
        std::this_thread::sleep_for(std::chrono::microseconds(200));
      }
      if (unplug) ::shutdown(fd_, SHUT_RDWR);
    });
  }
  ~SoftBox() {
    stop_ = true;
    thread_.join();
    ::close(fd_);
  }
  // host [ns] of a box tick: exact, the test's truth
  std::int64_t host_ns_of_tick(std::uint64_t tick) const { return board_.options.origin_ns + static_cast<std::int64_t>(tick) * 1000; }
  std::atomic<int> garbage_bursts{0};
  std::atomic<bool> unplug{false};

 private:
  int fd_;
  soft_board board_{};
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

struct SocketPairTransport {
  int host_fd = -1, box_fd = -1;
  SocketPairTransport() {
    int fds[2];
    EXPECT_EQ(::socketpair(AF_UNIX, SOCK_STREAM, 0, fds), 0);
    host_fd = fds[0];
    box_fd = fds[1];
  }
};

TEST(SyncBoxLink, TriggersTimestampsAndHostTimesFromTheFirmwareCore) {
  SocketPairTransport pair;
  const auto refused = open_byte_transport("bluetooth:box");
  ASSERT_FALSE(refused);
  EXPECT_NE(refused.status().message().find("expected usb"), std::string::npos);
  std::unique_ptr<ByteTransport> host = adopt_fd_transport(pair.host_fd, "socketpair");
  SoftBox box(pair.box_fd);
  SyncBoxLinkOptions options;
  options.outputs.push_back({0, TriggerOutput::Mode::kFollow, 0, 3, 10, 0.001, 0.0005});  // 30 fps, 1 ms after the sync
  options.led_output = 0;
  options.ping_interval_s = 0.2;
  SyncBoxLink link(host.get(), options, transport::monotonic_ns, ClockSource::kHostMonotonic);
  ASSERT_TRUE(link.start().is_ok());
  EXPECT_EQ(link.hello().box_id, 0x5B0Cu);
  std::vector<SyncEvent> events;
  const std::int64_t until = transport::monotonic_ns() + 3'000'000'000LL;
  box.garbage_bursts = 3;
  while (transport::monotonic_ns() < until) ASSERT_TRUE(link.poll(50, &events).is_ok());
  std::vector<const SyncEvent*> sync, camera;
  for (const SyncEvent& e : events) (e.channel == 0 ? sync : camera).push_back(&e);
  EXPECT_NEAR(static_cast<double>(sync.size()), 300, 15);
  EXPECT_NEAR(static_cast<double>(camera.size()), 90, 6);
  ASSERT_GT(camera.size(), 30u);
  for (std::size_t i = 1; i < sync.size(); ++i) EXPECT_EQ(sync[i]->counter, sync[i - 1]->counter + 1);
  // the cameras at 3/10 of the sync's rate, 1 ms after an edge every 10/3 edges
  const double camera_period_ns = static_cast<double>(camera.back()->t_ns - camera.front()->t_ns) / static_cast<double>(camera.back()->counter - camera.front()->counter);
  EXPECT_NEAR(camera_period_ns, 1e9 / 30 * (1 - 40e-6), 20);
  // host times: the box's clock is the host's, 5 s behind; the model knows it within its bound
  // (the round trips' spread: a loaded machine delays the pings, and the bound says so)
  double worst_us = 0, worst_beyond_bound_us = -1e9, widest_bound_us = 0;
  for (const SyncEvent& e : events) {
    ASSERT_EQ(e.host_clock, ClockSource::kHostMonotonic);
    ASSERT_GE(e.host_uncertainty_ns, 0);
    const double error_us = std::abs(static_cast<double>(e.host_t_ns - box.host_ns_of_tick(static_cast<std::uint64_t>(e.t_ns / 1000)))) / 1000;
    worst_us = std::max(worst_us, error_us);
    worst_beyond_bound_us = std::max(worst_beyond_bound_us, error_us - e.host_uncertainty_ns / 1e3);
    widest_bound_us = std::max(widest_bound_us, e.host_uncertainty_ns / 1e3);
  }
  std::printf("soft box: %zu sync edges, %zu camera pulses, host time error max %.0f us (stated bound up to %.0f us; worst error beyond its bound %.0f us)\n",
              sync.size(), camera.size(), worst_us, widest_bound_us, worst_beyond_bound_us);
  EXPECT_LT(worst_beyond_bound_us, 500) << "each event's host time within the uncertainty it states";
  EXPECT_GE(link.counters().bad(), 3u) << link.counters().describe();
  EXPECT_EQ(link.counters().seq_gaps, 0u);
  ASSERT_TRUE(link.stop().is_ok());
  box.unplug = true;
  Status s;
  const std::int64_t give_up = transport::monotonic_ns() + 1'000'000'000;
  while (s.is_ok() && transport::monotonic_ns() < give_up) s = link.poll(20, &events);
  EXPECT_FALSE(s.is_ok()) << "an unplugged box ends the session within 1 s";
  EXPECT_NE(s.message().find("socketpair"), std::string::npos) << s.message();
}

TEST(SyncBoxLink, ABoxThatNeverAnswersTimesOutNamingIt) {
  SocketPairTransport pair;
  std::unique_ptr<ByteTransport> host = adopt_fd_transport(pair.host_fd, "silent box");
  SyncBoxLinkOptions options;
  options.reply_timeout_s = 0.3;
  SyncBoxLink link(host.get(), options, transport::monotonic_ns, ClockSource::kHostMonotonic);
  const std::int64_t t0 = transport::monotonic_ns();
  const Status s = link.start();
  EXPECT_FALSE(s.is_ok());
  EXPECT_NE(s.message().find("silent box"), std::string::npos) << s.message();
  EXPECT_NE(s.message().find("no answer"), std::string::npos) << s.message();
  EXPECT_LT(transport::monotonic_ns() - t0, 2'000'000'000LL);
  ::close(pair.box_fd);
}

}  // namespace
}  // namespace mvalign

namespace mvalign {
namespace {

TEST(SimSyncBox, EdgesThroughTheBoxProtocolComeBackBitExact) {
  // a 100 Hz mocap sync and a 30 fps camera, 20 ppm apart, over 100 s; counters past 2^32 on one
  std::vector<sim::PlannedEdge> edges;
  for (int f = 0; f < 10000; ++f) edges.push_back({f * 10'000'000LL, SyncEvent{1, true, static_cast<std::uint64_t>(f), 41'000'000'000LL + f * 10'000'200LL / 1000 * 1000}});
  for (int v = 0; v < 3000; ++v)
    edges.push_back({v * 33'333'333LL + 5, SyncEvent{0, true, 0xFFFFF000ull + static_cast<std::uint64_t>(v), 41'000'000'000LL + (v * 33'334'000LL / 1000) * 1000}});
  std::stable_sort(edges.begin(), edges.end(), [](const auto& a, const auto& b) { return a.log_ns < b.log_ns; });
  const std::vector<sim::BoxBytes> bytes = sim::sync_box_bytes(edges);
  DecoderCounters counters;
  const auto back = sim::decode_sync_box_bytes(bytes, &counters);
  ASSERT_EQ(back.size(), edges.size());
  std::size_t differ = 0;
  for (std::size_t i = 0; i < edges.size(); ++i) {
    const SyncEvent &a = edges[i].edge, &b = back[i].second;
    differ += a.channel != b.channel || a.counter != b.counter || a.t_ns != b.t_ns || a.rising != b.rising;
    EXPECT_GE(back[i].first, edges[i].log_ns) << "sent after it happened";
    EXPECT_LE(back[i].first, edges[i].log_ns + 5'000'000) << "within the box's 5 ms flush";
  }
  EXPECT_EQ(differ, 0u);
  EXPECT_EQ(counters.bad() + counters.seq_gaps + counters.counter_gaps, 0u) << counters.describe();
  EXPECT_EQ(back.front().second.box_id, sim::kSimBoxId);
}

}  // namespace
}  // namespace mvalign
