#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "align/online/linear_warp_lock.hpp"

namespace mvalign {
namespace {

constexpr double kRate = 30;  // video frames per second

// Evidence as the window steps give it: the true warp plus half a frame of DTW noise (the 5-minute
// built-in session: a robust sd of 25 ms at 30 fps), and now
// and then a stretch that strays (a slow movement whose cost valley is flat).
void feed(LinearWarpLock* lock, std::int64_t from, std::int64_t to, double (*truth)(std::int64_t), std::mt19937* rng) {
  std::normal_distribution<double> noise(0, 0.5 / kRate);
  for (std::int64_t i = from; i < to; ++i) {
    double t = truth(i) + noise(*rng);
    if (i % 600 >= 500 && i % 600 < 530) t += 4 / kRate;  // 1 s in 20 strays by 4 frames
    lock->add_evidence(i, t);
    if (i % 5 == 4) lock->refit();
  }
}

double drifting_line(std::int64_t i) { return 12.5 + (1 + 200e-6) * static_cast<double>(i) / kRate; }
// Another performer: the tempo swings 10 % either way over 16 s.
double swinging_tempo(std::int64_t i) {
  const double t = static_cast<double>(i) / kRate;
  return 3 + t + 0.1 * 16 / (2 * M_PI) * std::sin(2 * M_PI * t / 16);
}

TEST(LinearWarpLock, LocksOntoTheLineOfOnePerformanceAndFindsItsDrift) {
  LinearWarpLock lock;
  std::mt19937 rng(1);
  feed(&lock, 0, static_cast<std::int64_t>(10 * kRate), drifting_line, &rng);
  EXPECT_FALSE(lock.locked()) << "10 s are too few";
  feed(&lock, static_cast<std::int64_t>(10 * kRate), static_cast<std::int64_t>(90 * kRate), drifting_line, &rng);
  ASSERT_TRUE(lock.locked());
  EXPECT_NEAR((lock.rate() - 1) * 1e6, 200, 60) << "[ppm]";
  // Over a minute of evidence the line is a few milliseconds from the truth (one frame: 33 ms).
  for (std::int64_t i : {1500, 2700, 3000}) EXPECT_NEAR(lock.at(i), drifting_line(i), 0.004) << "frame " << i;
  EXPECT_LT(lock.residual_s(), 1.5 / kRate);
}

TEST(LinearWarpLock, DoesNotLockOntoAWarpWhoseTempoChanges) {
  LinearWarpLock lock;
  std::mt19937 rng(2);
  for (std::int64_t to = 300; to <= 2700; to += 300) {
    feed(&lock, to - 300, to, swinging_tempo, &rng);
    EXPECT_FALSE(lock.locked()) << "after " << to << " frames";
  }
}

TEST(LinearWarpLock, BreaksWhenTheEstimatesLeaveTheLine) {
  LinearWarpLock lock;
  std::mt19937 rng(3);
  feed(&lock, 0, 1200, drifting_line, &rng);
  ASSERT_TRUE(lock.locked());
  // A stray second of 4 frames does not break it...
  for (std::int64_t i = 1200; i < 1230; ++i) lock.check_departure(i, drifting_line(i) + 4 / kRate);
  for (std::int64_t i = 1230; i < 1290; ++i) lock.check_departure(i, drifting_line(i));
  EXPECT_TRUE(lock.locked());
  EXPECT_EQ(lock.breaks(), 0);
  // ...two seconds half a second off do (the video jumped, or it is another performer).
  for (std::int64_t i = 1290; i < 1290 + 2 * kRate; ++i) lock.check_departure(i, drifting_line(i) + 0.5);
  EXPECT_FALSE(lock.locked());
  EXPECT_EQ(lock.breaks(), 1);
  // The evidence went with it: a new line needs its own min_span_s.
  feed(&lock, 1400, 1700, drifting_line, &rng);
  EXPECT_FALSE(lock.locked());
}

TEST(LinearWarpLock, StaysOffWhenDisabled) {
  LinearWarpLockOptions o;
  o.enabled = false;
  LinearWarpLock lock(o);
  std::mt19937 rng(4);
  feed(&lock, 0, 1800, drifting_line, &rng);
  EXPECT_FALSE(lock.locked());
}

TEST(LinearWarpLock, BadOptionsAreRefused) {
  LinearWarpLockOptions o;
  EXPECT_TRUE(o.check());
  o.fit_s = 10;  // below min_span_s
  EXPECT_FALSE(o.check());
  o = {};
  o.max_rate_error = 0;
  EXPECT_FALSE(o.check());
}

}  // namespace
}  // namespace mvalign
