// The sync box's counters against the streams' frame numbers: the LED frame code read back from
// video, votes from host-clock stamps, and SyncClock learning both offsets (synthetic sessions
// with known offsets, latencies, noise and losses).
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "align/online/counter_vote.hpp"
#include "align/online/led_code_reader.hpp"
#include "align/online/sync_clock.hpp"

namespace mvalign {
namespace {

// The LED region's level in a frame showing pulse `pulse`: off/on levels that drift with the
// camera's auto exposure over minutes, sensor noise, and a share of frames read wrong.
struct LedCamera {
  std::mt19937 rng{7};
  double misread = 0.03;
  float level(std::int64_t pulse, std::int64_t frame) {
    std::normal_distribution<float> noise(0.f, 5.f);
    std::uniform_real_distribution<float> u(0.f, 1.f);
    const float gain = 1.f + 0.3f * std::sin(static_cast<float>(frame) / 900.f);
    int bit = led_code_bit(pulse);
    if (u(rng) < misread) bit = 1 - bit;
    return gain * (bit ? 150.f : 60.f) + noise(rng);
  }
};

TEST(LedCodeReader, ReadsThePulseOfEveryFrameThroughNoiseLossesAndMisreads) {
  LedCodeReader reader;
  LedCamera camera;
  std::mt19937 rng(3);
  std::bernoulli_distribution lost(0.1);
  const std::int64_t pulse_of_frame_0 = 51234;  // the box started 28 min before the camera (the code's period is 18 min)
  int frames_to_read = -1, fed = 0;
  for (std::int64_t f = 0; f < 3000; ++f) {
    if (lost(rng)) continue;  // never arrived: a gap in the frame numbers
    reader.feed(f, camera.level(pulse_of_frame_0 + f, f));
    ++fed;
    if (reader.phase() && frames_to_read < 0) frames_to_read = fed;
    if (reader.phase()) {
      EXPECT_EQ((f + *reader.phase()) % kLedCodePeriod, (pulse_of_frame_0 + f) % kLedCodePeriod) << f;
    }
  }
  std::printf("  LED code: read after %d frames (3 %% misread, 10 %% lost), agreement %.2f\n", frames_to_read, reader.agreement());
  EXPECT_GT(frames_to_read, 0);
  EXPECT_LE(frames_to_read, 120) << "4 s at 30 fps, inside alignment.sync_acquire_s";
  EXPECT_EQ(reader.readings(), 1u) << "held through 3000 frames";
}

TEST(LedCodeReader, NeverReadsARegionWithoutTheCode) {
  std::mt19937 rng(11);
  std::normal_distribution<float> noise(0.f, 5.f);
  std::bernoulli_distribution coin(0.5);
  LedCodeReader steady, flicker, blink;
  for (std::int64_t f = 0; f < 2000; ++f) {
    steady.feed(f, 100.f + noise(rng));                      // no LED there
    flicker.feed(f, (coin(rng) ? 150.f : 60.f) + noise(rng));  // something blinking at random
    blink.feed(f, ((f / 15) % 2 ? 150.f : 60.f) + noise(rng)); // a lamp blinking on its own
  }
  EXPECT_FALSE(steady.phase());
  EXPECT_FALSE(flicker.phase());
  EXPECT_FALSE(blink.phase());
  EXPECT_EQ(steady.agreement(), 0.0) << "no contrast: no bits at all";
}

TEST(LedCodeReader, ReadsAgainAfterTheBoxRestarts) {
  LedCodeReader reader;
  LedCamera camera;
  for (std::int64_t f = 0; f < 600; ++f) reader.feed(f, camera.level(f + 100, f));
  ASSERT_TRUE(reader.phase());
  EXPECT_EQ(*reader.phase(), 100);
  for (std::int64_t f = 600; f < 1200; ++f) reader.feed(f, camera.level(f - 600, f));  // the code starts again at frame 600
  ASSERT_TRUE(reader.phase());
  EXPECT_EQ(*reader.phase(), kLedCodePeriod - 600);
  EXPECT_EQ(reader.readings(), 2u);
}

TEST(CounterVote, TakesTheOffsetMostStampsAgreeOnAndNoneWhenTheLatencyIsHalfAPeriodOut) {
  CounterVote vote;
  std::mt19937 rng(5);
  std::normal_distribution<double> jitter(0, 0.08);  // periods
  for (std::int64_t f = 0; f < 20; ++f) vote.vote(f, f + 241 + jitter(rng));
  EXPECT_FALSE(vote.offset()) << "20 votes, 30 needed";
  for (std::int64_t f = 20; f < 100; ++f) vote.vote(f, f + (f % 25 == 0 ? 242 : 241) + jitter(rng));  // a late stamp now and then
  ASSERT_TRUE(vote.offset());
  EXPECT_EQ(*vote.offset(), 241);
  CounterVote between;
  for (std::int64_t f = 0; f < 200; ++f) between.vote(f, f + 241.5 + jitter(rng));
  EXPECT_LT(between.votes(), 200u);
  EXPECT_FALSE(between.offset()) << "stamps half-way between edges: split or no votes, never an offset";
  EXPECT_GT(between.off_edge(), 100u);
}

// A box whose clock runs 30 ppm fast; its counters count from its start, ahead of the streams'
// frame numbers by 1000 (camera, 30 fps) and 241 (mocap, 100 Hz). The host's clock model puts
// each edge on the host clock (CLOCK_MONOTONIC) to within 50 us.
struct StudioBox {
  static constexpr std::int64_t kCameraLead = 1000, kMocapLead = 241;
  static constexpr double kVideoStartS = 1.7;  // the camera's frame 0, on the mocap's timeline
  std::mt19937 rng{9};
  static std::int64_t host_ns(double mocap_s) { return 5'000'000'000 + std::llround(mocap_s * 1e9); }
  static std::int64_t box_ns(double mocap_s) { return std::llround((mocap_s + 3.0) * (1 + 30e-6) * 1e6) * 1000; }
  SyncEvent edge(std::uint8_t channel, std::int64_t counter, double mocap_s) {
    std::normal_distribution<double> model_error(0, 20e3);
    SyncEvent e{channel, true, static_cast<std::uint64_t>(counter), box_ns(mocap_s)};
    e.host_t_ns = host_ns(mocap_s) + std::llround(model_error(rng));
    e.host_uncertainty_ns = 50'000;
    e.host_clock = ClockSource::kHostMonotonic;
    return e;
  }
  static double video_s(std::int64_t v) { return kVideoStartS + v / 30.0; }
};

// Feeds [from_s, to_s) of the mocap timeline: edges, mocap frames (arriving 4-6 ms after their
// edge, reporting 4 ms), video frames (stamped at the exposure start, with the LED if `led`).
void feed_studio(SyncClock* c, StudioBox* box, LedCamera* led, double from_s, double to_s) {
  std::uniform_real_distribution<double> network(0, 2e-3);
  for (std::int64_t f = std::llround(from_s * 100); f < std::llround(to_s * 100); ++f) {
    c->feed(box->edge(1, f + StudioBox::kMocapLead, f / 100.0));
    c->feed_mocap(f, StudioBox::host_ns(f / 100.0 + 4e-3 + network(box->rng)), ClockSource::kHostMonotonic, 4e-3);
    const double next_s = (f + 1) / 100.0;
    for (std::int64_t v = std::max<std::int64_t>(0, std::llround(std::ceil((f / 100.0 - StudioBox::kVideoStartS) * 30))); StudioBox::video_s(v) < next_s; ++v) {
      if (StudioBox::video_s(v) < f / 100.0) continue;
      c->feed(box->edge(0, v + StudioBox::kCameraLead, StudioBox::video_s(v)));
      c->feed_video(v, StudioBox::host_ns(StudioBox::video_s(v)) + 200'000, ClockSource::kHostMonotonic,
                    led ? led->level(v + StudioBox::kCameraLead, v) : -1.f);
    }
  }
}

TEST(SyncClock, LearnsBothOffsetsFromTheLedCodeAndHostStamps) {
  StudioBox box;
  LedCamera led;
  SyncClockOptions o;
  o.camera_latency_s = 200e-6;
  SyncClock c(o);
  feed_studio(&c, &box, &led, 0, 2.5);
  EXPECT_FALSE(c.ready()) << "24 video frames: neither the LED read nor enough votes";
  feed_studio(&c, &box, &led, 2.5, 10);
  ASSERT_TRUE(c.ready()) << c.describe();
  EXPECT_EQ(*c.camera_offset(), StudioBox::kCameraLead);
  EXPECT_EQ(c.camera_offset_source(), OffsetSource::kLedCode);
  EXPECT_EQ(*c.mocap_offset(), StudioBox::kMocapLead);
  EXPECT_EQ(c.mocap_offset_source(), OffsetSource::kHostTimes);
  for (std::int64_t v : {0, 100, 240, 600})
    EXPECT_NEAR(*c.mocap_frame_of(v), StudioBox::video_s(v) * 100, 1e-3) << v;
  std::printf("  %s\n", c.describe().c_str());
  EXPECT_NE(c.describe().find("camera offset +1000 (led code)"), std::string::npos) << c.describe();
}

TEST(SyncClock, TakesTheCameraOffsetFromHostStampsWithoutAnLed) {
  StudioBox box;
  SyncClockOptions o;
  o.camera_latency_s = 200e-6;
  SyncClock c(o);
  feed_studio(&c, &box, nullptr, 0, 5);
  ASSERT_TRUE(c.ready()) << c.describe();
  EXPECT_EQ(*c.camera_offset(), StudioBox::kCameraLead);
  EXPECT_EQ(c.camera_offset_source(), OffsetSource::kHostTimes);
  // A latency stated half a frame out: no vote holds, and the status says why.
  SyncClockOptions wrong = o;
  wrong.camera_latency_s = 0.5 / 30;
  SyncClock w(wrong);
  StudioBox box2;
  feed_studio(&w, &box2, nullptr, 0, 5);
  EXPECT_FALSE(w.ready());
  EXPECT_NE(w.describe().find("latency wrong?"), std::string::npos) << w.describe();
}

TEST(SyncClock, OffsetsSetOrUnknownAndStartedAgainWithTheBox) {
  StudioBox box;
  SyncClockOptions set;
  set.camera_offset = "1000";
  set.mocap_offset = "241";
  SyncClock c(set);
  for (std::int64_t f = 0; f < 300; ++f) c.feed(box.edge(1, f + 241, f / 100.0));
  for (std::int64_t v = 0; v < 40; ++v) c.feed(box.edge(0, v + 1000, StudioBox::video_s(v)));
  ASSERT_TRUE(c.ready());
  EXPECT_EQ(c.camera_offset_source(), OffsetSource::kSet);
  EXPECT_NEAR(*c.mocap_frame_of(20), StudioBox::video_s(20) * 100, 1e-3);

  SyncClockOptions bad;
  bad.camera_offset = "12x";
  EXPECT_NE(bad.check().message().find("sync.camera_offset must be auto or an integer"), std::string::npos);

  // Edges without host time and no LED: nothing to learn from, and the status says so.
  SyncClock blind;
  for (std::int64_t f = 0; f < 300; ++f) blind.feed({1, true, static_cast<std::uint64_t>(f), StudioBox::box_ns(f / 100.0)});
  for (std::int64_t v = 0; v < 40; ++v) blind.feed({0, true, static_cast<std::uint64_t>(v), StudioBox::box_ns(StudioBox::video_s(v))});
  EXPECT_FALSE(blind.ready());
  EXPECT_NE(blind.describe().find("carry no host time"), std::string::npos) << blind.describe();

  // The box restarts (counters from 0): what was learnt of the camera goes with the old counters.
  SyncClockOptions o;
  SyncClock learnt(o);
  LedCamera led;
  feed_studio(&learnt, &box, &led, 0, 6);
  ASSERT_TRUE(learnt.camera_offset());
  learnt.feed(box.edge(0, 0, 6.5));
  EXPECT_FALSE(learnt.camera_offset());
  EXPECT_FALSE(learnt.ready());
}

}  // namespace
}  // namespace mvalign
