// The input gate: frames that decode but cannot be real (negative numbers, numbering leaps,
// absurd rates, joints kilometres away, thousands of persons) are refused with their reason; a
// jump that the following frames confirm becomes the numbering; one mocap and one keypoint source
// are followed at a time, another taking over only after the first fell silent.
#include <gtest/gtest.h>

#include <cmath>

#include "io/transport/frame_rate_check.hpp"
#include "io/transport/input_gate.hpp"

namespace mvalign::transport {
namespace {

constexpr std::int64_t kMs = 1'000'000;

Message mocap(std::int64_t number, double rate_hz = 100, const std::string& source = "vicon") {
  MocapFrame f;
  f.frame_number = number;
  f.rate_hz = rate_hz;
  for (auto& p : f.joint_in_world_m) p = {0.1f, 0.2f, 1.0f};
  return Message{{static_cast<std::uint64_t>(number), 0, ClockSource::kHostMonotonic, source}, f};
}

Message keypoints(std::int64_t index, const std::string& source = "det") {
  KeypointFrame k;
  k.video_frame_index = index;
  for (auto& kp : k.persons.emplace_back().keypoints) kp = {100, 200, 0.9f};
  return Message{{static_cast<std::uint64_t>(index), 0, ClockSource::kHostMonotonic, source}, k};
}

TEST(InputGate, PassesAPlausibleStream) {
  InputGate gate;
  for (int i = 0; i < 100; ++i) {
    EXPECT_FALSE(gate.refuse_source(InputStream::kMocap, "vicon", i * 10 * kMs));
    EXPECT_FALSE(gate.refuse_content(InputStream::kMocap, mocap(i), i * 10 * kMs));
  }
  // A real gap (a minute without the camera) is no leap.
  EXPECT_FALSE(gate.refuse_content(InputStream::kKeypoints, keypoints(10), 0));
  EXPECT_FALSE(gate.refuse_content(InputStream::kKeypoints, keypoints(10 + 1800), 60'000 * kMs));
}

TEST(InputGate, RefusesFramesThatCannotBeRealWithTheirReason) {
  InputGate gate;
  auto reason = [&](const Message& m, InputStream s) { return gate.refuse_content(s, m, 0).value_or("passed"); };
  EXPECT_NE(reason(mocap(-5), InputStream::kMocap).find("negative"), std::string::npos);
  EXPECT_NE(reason(mocap(1, 1e9), InputStream::kMocap).find("mocap rate 1e+09 Hz"), std::string::npos);
  EXPECT_NE(reason(mocap(1, std::nan("")), InputStream::kMocap).find("rate nan"), std::string::npos);
  Message mm = mocap(1);
  std::get<MocapFrame>(mm.payload).joint_in_world_m[0] = {1500, 200, 900};  // millimetres
  EXPECT_NE(reason(mm, InputStream::kMocap).find("not metres"), std::string::npos) << reason(mm, InputStream::kMocap);
  std::get<MocapFrame>(mm.payload).occluded[0] = true;  // an occluded joint's position is not read
  EXPECT_EQ(reason(mm, InputStream::kMocap), "passed");
  Message many = keypoints(1);
  std::get<KeypointFrame>(many.payload).persons.resize(10000);
  EXPECT_NE(reason(many, InputStream::kKeypoints).find("10000 persons"), std::string::npos);
  Message far = keypoints(1);
  std::get<KeypointFrame>(far.payload).persons[0].keypoints[3] = {3e9f, 1, 1};
  EXPECT_NE(reason(far, InputStream::kKeypoints).find("beyond any image"), std::string::npos);
  EXPECT_NE(reason(keypoints(-1), InputStream::kKeypoints).find("negative"), std::string::npos);
}

TEST(InputGate, ALeapIsRefusedUntilFramesInStepConfirmIt) {
  InputGate gate;
  for (int i = 0; i < 10; ++i) ASSERT_FALSE(gate.refuse_content(InputStream::kKeypoints, keypoints(i), i * 33 * kMs));
  const std::int64_t leap = std::int64_t{1} << 40;
  const std::optional<std::string> why = gate.refuse_content(InputStream::kKeypoints, keypoints(leap), 330 * kMs);
  ASSERT_TRUE(why);
  EXPECT_NE(why->find("jumps by +1099511627767"), std::string::npos) << *why;
  // Interleaved with the real stream, lone leaps stay refused and the real frames pass.
  for (int i = 10; i < 100; ++i) {
    EXPECT_FALSE(gate.refuse_content(InputStream::kKeypoints, keypoints(i), i * 33 * kMs));
    EXPECT_TRUE(gate.refuse_content(InputStream::kKeypoints, keypoints(leap + (i % 2) * 1000), i * 33 * kMs));
  }
  // A numbering that really moved: 30 frames in step make it the stream's.
  int refused = 0;
  for (int i = 0; i < 40; ++i) refused += gate.refuse_content(InputStream::kKeypoints, keypoints(leap + 50'000'000 + i), (4000 + i * 33) * kMs).has_value();
  EXPECT_EQ(refused, 29);
}

TEST(InputGate, FollowsOneSourcePerStreamUntilItFallsSilent) {
  InputGate gate({.follow_stall_s = 2});
  auto passes = [&](const std::string& source, std::int64_t t_ns, std::int64_t number = 1) {
    return !gate.refuse_source(InputStream::kMocap, source, t_ns) && !gate.refuse_content(InputStream::kMocap, mocap(number, 100, source), t_ns);
  };
  EXPECT_FALSE(passes("flood", 0, -1)) << "nonsense does not take the stream";
  EXPECT_TRUE(passes("vicon", 0));
  const std::optional<std::string> second = gate.refuse_source(InputStream::kMocap, "stray", 100 * kMs);
  ASSERT_TRUE(second);
  EXPECT_NE(second->find("'stray' is a second mocap source: following 'vicon'"), std::string::npos) << *second;
  EXPECT_TRUE(passes("vicon", 1000 * kMs, 2));
  EXPECT_FALSE(passes("stray", 2500 * kMs));  // vicon silent for 1.5 s only
  EXPECT_TRUE(passes("stray", 3500 * kMs));   // 2.5 s: stray takes over, numbered afresh
  EXPECT_FALSE(passes("vicon", 3600 * kMs, 3));
  // A configured source is followed whoever sends first, and never replaced.
  InputGate pinned({.follow_stall_s = 2, .mocap_source = "vicon"});
  EXPECT_TRUE(pinned.refuse_source(InputStream::kMocap, "stray", 0));
  EXPECT_FALSE(pinned.refuse_source(InputStream::kMocap, "vicon", 0));
  EXPECT_NE(pinned.refuse_source(InputStream::kMocap, "stray", 60'000 * kMs).value_or("").find("not the mocap source configured"), std::string::npos);
  // Video and sync take any number of sources, up to the bound.
  InputGate small({.max_sources = 3});
  for (int i = 0; i < 3; ++i) {
    const std::string name = "cam" + std::to_string(i);
    EXPECT_FALSE(small.refuse_source(InputStream::kVideo, name, 0));
    EXPECT_FALSE(small.refuse_content(InputStream::kVideo, Message{{0, 0, ClockSource::kHostMonotonic, name}, VideoFrame{}}, 0));
  }
  EXPECT_TRUE(small.refuse_source(InputStream::kVideo, "cam3", 0));
  EXPECT_FALSE(small.refuse_source(InputStream::kVideo, "cam1", 0));
}

}  // namespace
}  // namespace mvalign::transport

// The video's rate from its frames' capture times, against the configured one.
TEST(FrameRateCheck, SaysOnceWhenTheCameraRunsAtAnotherRate) {
  mvalign::transport::FrameRateCheck at_30(30);
  std::optional<double> said;
  int times = 0;
  // 25 fps with 1 ms of jitter, a dropped frame in every 20 and one frame delivered late.
  for (std::int64_t i = 0; i < 300; ++i) {
    if (i % 20 == 7) continue;
    const std::int64_t t_ns = i * 40'000'000 + ((i * 7919) % 3 - 1) * 1'000'000;
    if (auto hz = at_30.add(i, t_ns)) said = hz, ++times;
  }
  ASSERT_TRUE(said);
  EXPECT_EQ(times, 1);
  EXPECT_NEAR(*said, 25.0, 0.5);
  EXPECT_NEAR(at_30.measured_hz(), 25.0, 0.5);
}

TEST(FrameRateCheck, IsQuietAtTheConfiguredRateAndThroughRestarts) {
  mvalign::transport::FrameRateCheck at_30(30);
  for (std::int64_t i = 0; i < 300; ++i) EXPECT_FALSE(at_30.add(i, i * 33'333'333 + (i % 2) * 2'000'000));
  // A publisher restart (numbers back to 0) and a clock jump measure afresh, and say nothing.
  for (std::int64_t i = 0; i < 100; ++i) EXPECT_FALSE(at_30.add(i, 5'000'000'000'000 + i * 33'333'333));
  EXPECT_NEAR(at_30.measured_hz(), 30.0, 0.1);
  mvalign::transport::FrameRateCheck few(30);
  for (std::int64_t i = 0; i < 30; ++i) EXPECT_FALSE(few.add(i, i * 40'000'000));  // too few frames to tell
  EXPECT_TRUE(std::isnan(few.measured_hz()));
}
