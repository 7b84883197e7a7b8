#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "align/clean/keypoint_cleaner.hpp"

namespace mvalign {
namespace {

// Smooth ground-truth tracks: each joint on its own slow Lissajous curve, left and right
// joints 120 px apart so that a swap is unambiguous.
struct Scene {
  KeypointSequence truth, detected;
};

Scene make_scene(int frames, double noise_px, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0, noise_px);
  Scene s;
  for (KeypointSequence* k : {&s.truth, &s.detected}) {
    k->rate_hz = 30;
    k->frame_index.resize(static_cast<std::size_t>(frames));
    for (int r = 0; r < frames; ++r) k->frame_index[static_cast<std::size_t>(r)] = r;
    k->person_count.assign(static_cast<std::size_t>(frames), 1);
    k->keypoints.resize(static_cast<std::size_t>(frames) * kJointCount);
  }
  for (int r = 0; r < frames; ++r)
    for (int j = 0; j < kJointCount; ++j) {
      const Joint joint = joint_at(j);
      const double side = is_left(joint) ? 60 : is_right(joint) ? -60 : 0;
      const double t = r / 30.0;
      const double x = 640 + side + 40 * std::sin(0.7 * t + j) , y = 200 + 25 * j + 30 * std::cos(0.5 * t + 2 * j);
      s.truth.keypoints[KeypointSequence::at(r, joint)] = {static_cast<float>(x), static_cast<float>(y), 1.0f};
      s.detected.keypoints[KeypointSequence::at(r, joint)] = {static_cast<float>(x + n(rng)), static_cast<float>(y + n(rng)), 0.8f};
    }
  return s;
}

double rms_error(const KeypointSequence& a, const KeypointSequence& truth, int* counted = nullptr) {
  double sum = 0;
  int n = 0;
  for (std::size_t k = 0; k < a.keypoints.size(); ++k) {
    if (a.keypoints[k].confidence <= 0) continue;
    sum += std::pow(a.keypoints[k].x_px - truth.keypoints[k].x_px, 2) + std::pow(a.keypoints[k].y_px - truth.keypoints[k].y_px, 2);
    ++n;
  }
  if (counted) *counted = n;
  return std::sqrt(sum / std::max(n, 1));
}

TEST(KeypointCleaner, SmoothingReducesDetectorNoise) {
  const Scene s = make_scene(600, 4.0, 1);
  Result<CleanedKeypoints> smooth = clean_keypoints(s.detected);
  ASSERT_TRUE(smooth) << smooth.status().message();
  KeypointCleanerOptions causal;
  causal.smooth = false;
  Result<CleanedKeypoints> filtered = clean_keypoints(s.detected, causal);
  ASSERT_TRUE(filtered);
  const double raw = rms_error(s.detected, s.truth);
  const double f = rms_error(filtered->keypoints, s.truth);
  const double rts = rms_error(smooth->keypoints, s.truth);
  EXPECT_NEAR(raw, 4.0 * std::sqrt(2.0), 0.3);
  EXPECT_LT(f, 0.8 * raw) << "causal filter";
  EXPECT_LT(rts, 0.5 * raw) << "RTS smoother";
  EXPECT_LT(rts, f);
  // At a 99% gate, clean data loses at most about 1% of its detections.
  EXPECT_LT(smooth->rejected, 600 * kJointCount / 100);
}

// Fast motion under more noise than the filter assumes: the forward gate rejects what lies ahead
// of its lagging prediction more than what lies behind. Decided again against the smoothed track
// (symmetric_gate), fewer good detections are rejected and the cleaned joints lag less.
TEST(KeypointCleaner, TheSymmetricGateRejectsLessAndLagsLess) {
  std::mt19937 rng(5);
  std::normal_distribution<double> n(0, 7.0);
  KeypointSequence truth, detected;
  const int frames = 900;
  for (KeypointSequence* k : {&truth, &detected}) {
    k->rate_hz = 30;
    for (int r = 0; r < frames; ++r) k->frame_index.push_back(r), k->person_count.push_back(1);
    k->keypoints.resize(static_cast<std::size_t>(frames) * kJointCount);
  }
  auto x_at = [](int r, int j) { return 640 + 150 * std::sin(2 * M_PI * r / 45.0 + j); };  // 1.5 s swings, up to 21 px a frame
  for (int r = 0; r < frames; ++r)
    for (int j = 0; j < kJointCount; ++j) {
      const float x = static_cast<float>(x_at(r, j)), y = static_cast<float>(100 + 40 * j);
      truth.keypoints[KeypointSequence::at(r, joint_at(j))] = {x, y, 1.0f};
      detected.keypoints[KeypointSequence::at(r, joint_at(j))] = {static_cast<float>(x + n(rng)), static_cast<float>(y + n(rng)), 0.9f};
    }
  // Lag in frames: the least-squares tau of cleaned(t) = truth(t - tau), from the velocity.
  auto lag = [&](const CleanedKeypoints& c) {
    double num = 0, den = 0;
    for (int r = 1; r + 1 < frames; ++r)
      for (int j = 0; j < kJointCount; ++j) {
        const std::size_t k = KeypointSequence::at(r, joint_at(j));
        if (!(c.flags[k] & kMeasured)) continue;
        const double v = 0.5 * (x_at(r + 1, j) - x_at(r - 1, j));
        num += (truth.keypoints[k].x_px - c.keypoints.keypoints[k].x_px) * v;
        den += v * v;
      }
    return num / den;
  };
  KeypointCleanerOptions o;
  o.symmetric_gate = false;
  Result<CleanedKeypoints> forward = clean_keypoints(detected, o);
  o.symmetric_gate = true;
  Result<CleanedKeypoints> symmetric = clean_keypoints(detected, o);
  ASSERT_TRUE(forward && symmetric);
  std::printf("  forward gate: %d rejected, lag %.3f frames; symmetric: %d rejected, lag %.3f frames\n", forward->rejected, lag(*forward),
              symmetric->rejected, lag(*symmetric));
  EXPECT_LT(symmetric->rejected, forward->rejected);
  EXPECT_LT(std::abs(lag(*symmetric)), std::abs(lag(*forward)));
}

TEST(KeypointCleaner, GatesOutliers) {
  Scene s = make_scene(600, 3.0, 2);
  int outliers = 0;
  for (int r = 10; r < 600; r += 17) {  // isolated 90 px jumps
    Keypoint2& k = s.detected.keypoints[KeypointSequence::at(r, Joint::kRKnee)];
    k.x_px += 90;
    ++outliers;
  }
  Result<CleanedKeypoints> c = clean_keypoints(s.detected);
  ASSERT_TRUE(c);
  int caught = 0;
  for (int r = 10; r < 600; r += 17) caught += (c->flags[KeypointSequence::at(r, Joint::kRKnee)] & kRejected) != 0;
  EXPECT_EQ(caught, outliers);
  double worst = 0;
  for (int r = 0; r < 600; ++r) {
    const auto& a = c->keypoints.keypoints[KeypointSequence::at(r, Joint::kRKnee)];
    const auto& t = s.truth.keypoints[KeypointSequence::at(r, Joint::kRKnee)];
    worst = std::max(worst, static_cast<double>(std::hypot(a.x_px - t.x_px, a.y_px - t.y_px)));
  }
  EXPECT_LT(worst, 10.0) << "outliers do not pull the track";
}

TEST(KeypointCleaner, CorrectsLeftRightSwaps) {
  Scene s = make_scene(400, 3.0, 4);
  int swapped_frames = 0;
  for (int r = 100; r < 400; r += 50)
    for (int b = 0; b < 4; ++b, ++swapped_frames)  // bursts of 4 frames
      std::swap(s.detected.keypoints[KeypointSequence::at(r + b, Joint::kRWrist)],
                s.detected.keypoints[KeypointSequence::at(r + b, Joint::kLWrist)]);
  Result<CleanedKeypoints> c = clean_keypoints(s.detected);
  ASSERT_TRUE(c);
  int flagged = 0;
  for (int r = 100; r < 400; r += 50)
    for (int b = 0; b < 4; ++b) flagged += (c->flags[KeypointSequence::at(r + b, Joint::kRWrist)] & kSwapped) != 0;
  EXPECT_EQ(flagged, swapped_frames);
  EXPECT_LT(rms_error(c->keypoints, s.truth), 2.5);
  EXPECT_EQ(c->swapped, swapped_frames);
}

TEST(KeypointCleaner, FillsShortGapsOnly) {
  Scene s = make_scene(300, 2.0, 5);
  for (int r = 50; r < 55; ++r) s.detected.keypoints[KeypointSequence::at(r, Joint::kLElbow)].confidence = 0;   // 5 frames
  for (int r = 150; r < 180; ++r) s.detected.keypoints[KeypointSequence::at(r, Joint::kLElbow)].confidence = 0;  // 30 frames
  Result<CleanedKeypoints> c = clean_keypoints(s.detected);
  ASSERT_TRUE(c);
  for (int r = 50; r < 55; ++r) {
    const std::size_t k = KeypointSequence::at(r, Joint::kLElbow);
    EXPECT_TRUE(c->flags[k] & kFilled);
    EXPECT_GT(c->keypoints.keypoints[k].confidence, 0);
    EXPECT_LT(std::hypot(c->keypoints.keypoints[k].x_px - s.truth.keypoints[k].x_px,
                         c->keypoints.keypoints[k].y_px - s.truth.keypoints[k].y_px), 6.0);
  }
  int missing = 0;
  for (int r = 150; r < 180; ++r) missing += c->keypoints.keypoints[KeypointSequence::at(r, Joint::kLElbow)].confidence == 0;
  EXPECT_EQ(missing, 30 - KeypointCleanerOptions{}.max_gap_frames) << "the model fills up to max_gap_frames, no further";
  EXPECT_TRUE(c->flags[KeypointSequence::at(180, Joint::kLElbow)] & kMeasured) << "the track restarts";
}

TEST(KeypointCleaner, RejectsBadOptionsAndOrder) {
  const Scene s = make_scene(10, 1.0, 6);
  KeypointCleanerOptions bad;
  bad.measurement_sd_px = 0;
  EXPECT_FALSE(clean_keypoints(s.detected, bad));
  KeypointSequence reversed = s.detected;
  std::swap(reversed.frame_index[2], reversed.frame_index[3]);
  Result<CleanedKeypoints> r = clean_keypoints(reversed);
  ASSERT_FALSE(r);
  EXPECT_NE(r.status().message().find("must increase"), std::string::npos);
}

}  // namespace
}  // namespace mvalign
