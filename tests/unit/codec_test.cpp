#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <cstring>
#include <random>

#include "formats/file_bytes.hpp"
#include "golden_messages.hpp"
#include "io/wire/envelope_codec.hpp"
#include "mvalign_generated.h"

namespace mvalign {
namespace {

const std::filesystem::path kGolden = std::filesystem::path(MVALIGN_TEST_DATA) / "golden";

// Field-by-field equality through a second encode: decode(encode(m)) re-encodes to the same bytes.
void expect_round_trip(const Message& m) {
  const std::string bytes = wire::encode(m);
  Result<Message> back = wire::decode(bytes);
  ASSERT_TRUE(back) << back.status().message();
  EXPECT_EQ(back->header.seq, m.header.seq);
  EXPECT_EQ(back->header.source, m.header.source);
  EXPECT_EQ(back->payload.index(), m.payload.index());
  EXPECT_EQ(wire::encode(*back), bytes);
}

TEST(Codec, EveryPayloadRoundTrips) {
  for (const auto& [name, m] : testing::golden_messages()) {
    SCOPED_TRACE(name);
    expect_round_trip(m);
  }
}

TEST(Codec, DecodedFieldsMatch) {
  const auto messages = testing::golden_messages();
  Result<Message> mocap = wire::decode(wire::encode(messages[0].second));
  ASSERT_TRUE(mocap);
  const auto& a = std::get<MocapFrame>(messages[0].second.payload);
  const auto& b = std::get<MocapFrame>(mocap->payload);
  EXPECT_EQ(a, b);
  Result<Message> video = wire::decode(wire::encode(messages[2].second));
  ASSERT_TRUE(video);
  EXPECT_EQ(std::get<VideoFrame>(video->payload).data, std::get<VideoFrame>(messages[2].second.payload).data);
  EXPECT_EQ(std::get<VideoFrame>(video->payload).exposure_start_t_ns, 30'033'000'000LL);
  Result<Message> res = wire::decode(wire::encode(messages[4].second));
  ASSERT_TRUE(res);
  const auto& r = std::get<AlignmentResult>(res->payload);
  EXPECT_EQ(r.joints[4].flags, kFilled | kSwapped);
  EXPECT_DOUBLE_EQ(r.camera.calibration.intrinsics.fx_px, 1500);
  EXPECT_NEAR(r.camera.calibration.cam_from_world.rotation.w(), 0.5, 1e-12);
}

// ZeroMQ hands over bytes at any address: an Envelope at an odd one decodes as at an aligned one
// (FlatBuffers reads scalars in place; the sanitizer build caught the misaligned loads).
TEST(Codec, DecodesFromAnyAddress) {
  for (const auto& [name, m] : testing::golden_messages()) {
    SCOPED_TRACE(name);
    const std::string bytes = wire::encode(m);
    std::vector<std::uint8_t> shifted(bytes.size() + 3);
    std::memcpy(shifted.data() + 3, bytes.data(), bytes.size());
    Result<Message> back = wire::decode(std::span<const std::uint8_t>(shifted.data() + 3, bytes.size()));
    ASSERT_TRUE(back) << back.status().message();
    EXPECT_EQ(wire::encode(*back), bytes);
  }
}

// Golden bytes: the C++ encoder must keep producing exactly the committed buffers (set
// MVALIGN_WRITE_GOLDEN=1 to rewrite them after an intended schema change).
TEST(Codec, GoldenBuffersAreStable) {
  const bool write = std::getenv("MVALIGN_WRITE_GOLDEN") != nullptr;
  for (const auto& [name, m] : testing::golden_messages()) {
    const std::filesystem::path path = kGolden / (name + ".mva");
    const std::string bytes = wire::encode(m);
    if (write) {
      std::filesystem::create_directories(kGolden);
      ASSERT_TRUE(write_file_atomic(path, bytes));
      continue;
    }
    Result<std::string> committed = read_file_bytes(path);
    ASSERT_TRUE(committed) << committed.status().message();
    EXPECT_EQ(*committed, bytes) << name << ": encoder output changed; if intended, regenerate with MVALIGN_WRITE_GOLDEN=1";
    Result<Message> decoded = wire::decode(*committed);
    ASSERT_TRUE(decoded) << name << ": " << decoded.status().message();
    EXPECT_EQ(wire::encode(*decoded), *committed);
  }
}

TEST(Codec, RejectsWhatIsNotAValidEnvelope) {
  const std::string good = wire::encode(testing::golden_messages()[0].second);
  EXPECT_FALSE(wire::decode(std::string_view("")));
  EXPECT_FALSE(wire::decode(good.substr(0, 7)));
  std::string wrong_id = good;
  wrong_id[4] = 'X';
  Result<Message> r = wire::decode(wrong_id);
  ASSERT_FALSE(r);
  EXPECT_NE(r.status().message().find("identifier"), std::string::npos);
  // Every truncation fails verification cleanly, or (cutting only trailing alignment padding)
  // loses nothing.
  for (std::size_t n = 8; n < good.size(); ++n) {
    Result<Message> cut = wire::decode(good.substr(0, n));
    if (cut) {
      EXPECT_EQ(wire::encode(*cut), good) << "cut at " << n << " of " << good.size();
    }
  }
}

TEST(Codec, RejectsJointArraysOfTheWrongLength) {
  // Valid FlatBuffers, wrong content: a MocapFrame with 3 joints passes the verifier, not us.
  namespace p = ::mvalign::proto;
  flatbuffers::FlatBufferBuilder b;
  std::vector<p::Joint3> joints(3, p::Joint3(p::Vec3(1, 2, 3), false));
  auto frame = p::CreateMocapFrame(b, 1, 100, nullptr, 0, 0, 0, 0, b.CreateVectorOfStructs(joints));
  b.Finish(p::CreateEnvelope(b, 1, 0, p::ClockSource::Unknown, 0, p::Payload::MocapFrame, frame.Union()), wire::kFileIdentifier);
  Result<Message> r = wire::decode(std::span<const std::uint8_t>(b.GetBufferPointer(), b.GetSize()));
  ASSERT_FALSE(r);
  EXPECT_NE(r.status().message().find("MocapFrame.joints has 3 joints, expected 14"), std::string::npos) << r.status().message();
  // No payload at all.
  flatbuffers::FlatBufferBuilder e;
  e.Finish(p::CreateEnvelope(e, 1), wire::kFileIdentifier);
  EXPECT_FALSE(wire::decode(std::span<const std::uint8_t>(e.GetBufferPointer(), e.GetSize())));
}

TEST(Codec, RandomMutationsNeverCrash) {
  std::mt19937 rng(11);
  int rejected = 0, total = 0;
  for (const auto& [name, m] : testing::golden_messages()) {
    const std::string good = wire::encode(m);
    for (int trial = 0; trial < 300; ++trial) {
      std::string b = good;
      const int flips = 1 + static_cast<int>(rng() % 8);
      for (int i = 0; i < flips; ++i) b[rng() % b.size()] = static_cast<char>(rng());
      Result<Message> r = wire::decode(b);
      ++total;
      if (!r) { ++rejected; EXPECT_FALSE(r.status().message().empty()); }
    }
  }
  EXPECT_GT(rejected, 0);
  EXPECT_EQ(total, 300 * static_cast<int>(testing::golden_messages().size()));
}

}  // namespace
}  // namespace mvalign
