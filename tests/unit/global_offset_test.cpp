#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <algorithm>
#include <random>
#include <vector>

#include "align/temporal/global_offset.hpp"

namespace mvalign {
namespace {

// A head-height-like curve [m]: 1.45 m with slow, aperiodic rises and sinks of a few cm, from
// doubly smoothed noise tabulated at 100 Hz over 600 s (fixed seed: every test sees one curve).
double height_at(double t) {
  static const std::vector<double> table = [] {
    std::mt19937 rng(42);
    std::normal_distribution<double> n(0, 1);
    std::vector<double> x(60000);
    double v = 0, h = 0;
    for (double& y : x) {
      v = 0.995 * v + 0.02 * n(rng);   // velocity: smoothed noise
      h = 0.999 * h + 0.01 * v;        // height: integrated, mean-reverting
      y = h;
    }
    return x;
  }();
  const double pos = std::clamp(t * 100.0, 0.0, 59998.0);
  const auto i = static_cast<std::size_t>(pos);
  const double f = pos - static_cast<double>(i);
  return 1.45 + (1 - f) * table[i] + f * table[i + 1];
}

SampledSignal sample(double rate, double start, double duration, double px_per_m, double offset_s, double scale,
                     double noise, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0, noise);
  SampledSignal s;
  s.rate_hz = rate;
  s.start_s = start;
  const int count = static_cast<int>(duration * rate);
  for (int i = 0; i < count; ++i) {
    const double t = start + i / rate;
    s.value.push_back(px_per_m * height_at(scale * t + offset_s) + n(rng));
    s.valid.push_back(1);
  }
  return s;
}

TEST(GlobalOffset, FindsTheOffsetToASubFrame) {
  // Mocap 100 Hz for 120 s; video 30 fps for 60 s starting 23.4567 s into the mocap.
  const SampledSignal mocap = sample(100, 0, 120, 1.0, 0, 1.0, 0.0005, 1);
  const SampledSignal video = sample(30, 0, 60, 300.0, 23.4567, 1.0, 1.0, 2);
  GlobalTemporalOptions o;
  o.estimate_drift = false;
  Result<LinearTimeMap> m = estimate_global_offset(mocap, video, o);
  ASSERT_TRUE(m) << m.status().message();
  EXPECT_NEAR(m->offset_s, 23.4567, 0.010) << "within a third of a video frame";
  std::printf("  offset error %.2f ms, confidence %.2f, peak ratio %.2f\n", (m->offset_s - 23.4567) * 1e3, m->confidence, m->peak_ratio);
  EXPECT_GT(m->confidence, 0.3);
  EXPECT_GT(m->peak_correlation, 0.8);
}

TEST(GlobalOffset, HandlesVideoStartingFirstAndGaps) {
  // The video starts 2 s before the mocap; the video signal is in pixels; 3 s of it lost.
  const SampledSignal mocap = sample(100, 5.0, 90, 1.0, 0, 1.0, 0.0005, 3);
  SampledSignal video = sample(30, 0, 60, 250.0, -2.0 + 5.0, 1.0, 1.0, 4);
  for (int i = 600; i < 690; ++i) video.valid[static_cast<std::size_t>(i)] = 0;
  Result<LinearTimeMap> m = estimate_global_offset(mocap, video);
  ASSERT_TRUE(m) << m.status().message();
  EXPECT_NEAR(m->mocap_time_s(0.0), 3.0, 0.02) << "ratio " << m->peak_ratio << " corr " << m->peak_correlation << " drift " << m->drift_ppm << " windows " << m->drift_windows_used;
}

TEST(GlobalOffset, EstimatesRateDrift) {
  // The video clock runs 0.2% fast against the mocap clock.
  const SampledSignal mocap = sample(100, 0, 400, 1.0, 0, 1.0, 0.0005, 5);
  const SampledSignal video = sample(30, 0, 300, 300.0, 40.0, 1.002, 0.5, 6);
  Result<LinearTimeMap> m = estimate_global_offset(mocap, video);
  ASSERT_TRUE(m) << m.status().message();
  EXPECT_GE(m->drift_windows_used, 3);
  EXPECT_NEAR(m->drift_ppm, 2000, 300);
  // With drift, the map stays within a frame over the whole video.
  for (double t : {0.0, 150.0, 299.0}) EXPECT_NEAR(m->mocap_time_s(t), 1.002 * t + 40.0, 0.033) << t;
}

TEST(GlobalOffset, UnrelatedSignalsGiveLowConfidence) {
  const SampledSignal mocap = sample(100, 0, 120, 1.0, 0, 1.0, 0.0005, 7);
  std::mt19937 rng(8);
  std::normal_distribution<double> n(0, 1);
  SampledSignal noise;
  noise.rate_hz = 30;
  double walk = 0;
  for (int i = 0; i < 1800; ++i) { walk += n(rng); noise.value.push_back(walk); noise.valid.push_back(1); }
  Result<LinearTimeMap> m = estimate_global_offset(mocap, noise);
  if (m) {
    EXPECT_LT(m->confidence, 0.35);
    EXPECT_LT(m->peak_correlation, 0.5);
  }
  SampledSignal tiny = noise;
  tiny.value.resize(60);
  tiny.valid.resize(60);
  Result<LinearTimeMap> t = estimate_global_offset(mocap, tiny);
  ASSERT_FALSE(t);
  EXPECT_NE(t.status().message().find("at least 4 s"), std::string::npos);
}

TEST(GlobalOffset, HeadHeightSignalsFromSequences) {
  MocapSequence m;
  m.rate_hz = 100;
  m.resize(3);
  for (int f = 0; f < 3; ++f) {
    m.joint_in_world_m[MocapSequence::at(f, Joint::kNeck)] = {0, 0, 1.5 + 0.01 * f};
    m.joint_in_world_m[MocapSequence::at(f, Joint::kLAnkle)] = {0, 0, 0.1};
    m.valid[MocapSequence::at(f, Joint::kNeck)] = m.valid[MocapSequence::at(f, Joint::kLAnkle)] = 1;
  }
  const SampledSignal hm = mocap_head_height(m);
  EXPECT_NEAR(hm.value[2], 1.42, 1e-12);
  KeypointSequence k;
  k.frame_index = {10, 12};
  k.keypoints.resize(2 * kJointCount);
  for (int r = 0; r < 2; ++r) {
    k.keypoints[KeypointSequence::at(r, Joint::kHead)] = {100, 200.0f - r, 0.9f};
    k.keypoints[KeypointSequence::at(r, Joint::kLAnkle)] = {90, 700, 0.9f};
    k.keypoints[KeypointSequence::at(r, Joint::kRAnkle)] = {110, 690, 0.9f};
  }
  const SampledSignal hv = video_head_height(k, 30);
  ASSERT_EQ(hv.size(), 3);
  EXPECT_NEAR(hv.start_s, 10 / 30.0, 1e-12);
  EXPECT_EQ(hv.value[0], 500);
  EXPECT_FALSE(hv.valid[1]) << "frame 11 was not detected";
  EXPECT_EQ(hv.value[2], 501);
}

}  // namespace
}  // namespace mvalign
