#include <gtest/gtest.h>

#include <cmath>

#include "align/online/sync_clock.hpp"

namespace mvalign {
namespace {

// A box whose clock runs 50 ppm fast from its own origin; the camera at 30 fps starts 2.5 s
// into the mocap (100 Hz); edges at microsecond resolution.
constexpr double kVideoStartS = 2.5;
std::int64_t box_ns(double mocap_s) { return static_cast<std::int64_t>(std::llround((mocap_s + 17.0) * (1 + 50e-6) * 1e6)) * 1000; }
SyncEvent camera_edge(std::int64_t frame) { return {0, true, static_cast<std::uint64_t>(frame), box_ns(kVideoStartS + frame / 30.0)}; }
SyncEvent mocap_edge(std::int64_t frame) { return {1, true, static_cast<std::uint64_t>(frame), box_ns(frame / 100.0)}; }

// Counters taken as the frame numbers (the offsets stated): the line fits alone.
SyncClockOptions counters_are_frames() {
  SyncClockOptions o;
  o.camera_offset = o.mocap_offset = "0";
  return o;
}

void feed_seconds(SyncClock* c, double from_s, double to_s) {
  for (std::int64_t f = std::llround(from_s * 100); f < std::llround(to_s * 100); ++f) c->feed(mocap_edge(f));
  for (std::int64_t v = std::llround(std::max(0.0, from_s - kVideoStartS) * 30); v < std::llround((to_s - kVideoStartS) * 30); ++v) c->feed(camera_edge(v));
}

TEST(SyncClock, MapsAVideoFrameToTheMocapFrameExposedWithIt) {
  SyncClock c(counters_are_frames());
  EXPECT_FALSE(c.ready());
  EXPECT_FALSE(c.mocap_frame_of(0));
  feed_seconds(&c, 0, 10);
  ASSERT_TRUE(c.ready());
  for (std::int64_t v : {0, 100, 225, 900}) {  // 900: 20 s ahead of the last edge
    ASSERT_TRUE(c.mocap_frame_of(v));
    EXPECT_NEAR(*c.mocap_frame_of(v), (kVideoStartS + v / 30.0) * 100, 1e-3) << v;
  }
}

TEST(SyncClock, NeedsBothChannelsAndRisingEdges) {
  SyncClock c(counters_are_frames());
  for (std::int64_t f = 0; f < 200; ++f) c.feed(mocap_edge(f));
  EXPECT_FALSE(c.ready()) << "no camera edge yet";
  for (std::int64_t v = 0; v < 60; ++v) {
    SyncEvent e = camera_edge(v);
    e.rising = false;
    c.feed(e);
  }
  EXPECT_FALSE(c.ready()) << "falling edges do not count";
  for (std::int64_t v = 0; v < 60; ++v) c.feed(camera_edge(v));
  EXPECT_TRUE(c.ready());
}

TEST(SyncClock, RejectsAGlitchAndSurvivesMissingEdgesAndARestart) {
  SyncClock c(counters_are_frames());
  feed_seconds(&c, 0, 5);
  SyncEvent glitch = camera_edge(80);
  glitch.t_ns += 20'000'000;  // 20 ms off a 33 ms period
  c.feed(glitch);
  EXPECT_EQ(c.rejected(), 1u);
  // Edges missing (frames 75-99 never seen): the counters carry the mapping across.
  for (std::int64_t v = 100; v < 150; ++v) c.feed(camera_edge(v));
  EXPECT_NEAR(*c.mocap_frame_of(140), (kVideoStartS + 140 / 30.0) * 100, 1e-3);
  // The box restarts: counters from 0 again on another origin; the camera channel starts over.
  SyncEvent restart = camera_edge(0);
  restart.t_ns += 1'000'000'000'000;
  c.feed(restart);
  EXPECT_FALSE(c.ready()) << "one edge on the restarted channel";
}

}  // namespace
}  // namespace mvalign
