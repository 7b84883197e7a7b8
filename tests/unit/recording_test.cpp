#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "formats/file_bytes.hpp"
#include "golden_messages.hpp"
#include "io/recording/session_recording.hpp"
#include "io/wire/envelope_codec.hpp"

namespace mvalign {
namespace {

std::filesystem::path temp_path(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / ("mvalign_recording_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  return dir / name;
}

std::vector<recording::RecordedMessage> read_all(const std::filesystem::path& path, bool* complete, bool* truncated) {
  Result<recording::Player> p = recording::Player::open(path);
  EXPECT_TRUE(p) << p.status().message();
  std::vector<recording::RecordedMessage> out;
  if (!p) return out;
  for (;;) {
    Result<std::optional<recording::RecordedMessage>> m = p->next();
    EXPECT_TRUE(m) << m.status().message();
    if (!m || !m->has_value()) break;
    out.push_back(std::move(**m));
  }
  *complete = p->complete();
  *truncated = p->truncated();
  return out;
}

TEST(Recording, EveryMessageComesBackOnItsTopicInOrder) {
  const auto path = temp_path("round_trip.mcap");
  Result<recording::Recorder> r = recording::Recorder::create(path, {{"session", "test"}});
  ASSERT_TRUE(r) << r.status().message();
  const auto golden = testing::golden_messages();
  for (int round = 0; round < 3; ++round)
    for (std::size_t i = 0; i < golden.size(); ++i) ASSERT_TRUE(r->record(golden[i].second, 1000 * (round * 100 + i)));
  ASSERT_TRUE(r->close());
  bool complete = false, truncated = true;
  const auto back = read_all(path, &complete, &truncated);
  EXPECT_TRUE(complete);
  EXPECT_FALSE(truncated);
  ASSERT_EQ(back.size(), 3 * golden.size());
  for (std::size_t k = 0; k < back.size(); ++k) {
    const Message& want = golden[k % golden.size()].second;
    EXPECT_EQ(back[k].topic, transport::topic_of(want.payload));
    EXPECT_EQ(back[k].envelope, wire::encode(want));
    EXPECT_EQ(back[k].log_time_ns, 1000 * ((k / golden.size()) * 100 + k % golden.size()));
    ASSERT_TRUE(wire::decode(std::span<const std::uint8_t>(reinterpret_cast<const std::uint8_t*>(back[k].envelope.data()),
                                                           back[k].envelope.size())));
  }
}

TEST(Recording, ACutOffFileKeepsEveryCompleteRecord) {
  const auto path = temp_path("full.mcap");
  Result<recording::Recorder> r = recording::Recorder::create(path);
  ASSERT_TRUE(r);
  const auto golden = testing::golden_messages();
  std::vector<std::uint64_t> end_of_message;  // file size after each message
  for (int k = 0; k < 40; ++k) {
    ASSERT_TRUE(r->record(golden[static_cast<std::size_t>(k) % golden.size()].second, static_cast<std::uint64_t>(k)));
    end_of_message.push_back(r->bytes_written());
  }
  // Not closed: as after a crash (no summary, no footer).
  const std::string bytes = *read_file_bytes(path);
  ASSERT_EQ(bytes.size(), end_of_message.back());
  for (std::size_t cut = 8; cut <= bytes.size(); cut += 37) {
    const auto cut_path = temp_path("cut.mcap");
    ASSERT_TRUE(write_file_atomic(cut_path, bytes.substr(0, cut)));
    bool complete = true, truncated = false;
    const auto back = read_all(cut_path, &complete, &truncated);
    const auto whole = static_cast<std::size_t>(std::upper_bound(end_of_message.begin(), end_of_message.end(), cut) - end_of_message.begin());
    EXPECT_EQ(back.size(), whole) << "cut at byte " << cut;
    EXPECT_FALSE(complete);
  }
  ASSERT_TRUE(r->close());
}

TEST(Recording, NotAnMcapFileIsRefusedByName) {
  const auto path = temp_path("not.mcap");
  ASSERT_TRUE(write_file_atomic(path, "this is not a recording"));
  Result<recording::Player> p = recording::Player::open(path);
  ASSERT_FALSE(p);
  EXPECT_NE(p.status().message().find("not.mcap"), std::string::npos);
  EXPECT_NE(p.status().message().find("not an MCAP file"), std::string::npos);
}

TEST(Recording, AnAbsurdRecordLengthIsAnErrorWithItsOffset) {
  const auto path = temp_path("absurd.mcap");
  std::string bytes("\x89MCAP0\r\n", 8);
  bytes += std::string("\x05\xff\xff\xff\xff\xff\xff\xff\x7f", 9);
  bytes += std::string(64, 'x');
  ASSERT_TRUE(write_file_atomic(path, bytes));
  Result<recording::Player> p = recording::Player::open(path);
  ASSERT_TRUE(p);
  Result<std::optional<recording::RecordedMessage>> m = p->next();
  ASSERT_FALSE(m);
  EXPECT_NE(m.status().message().find("byte 8"), std::string::npos) << m.status().message();
}

}  // namespace
}  // namespace mvalign

namespace mvalign {
namespace {

// Written by the `mcap` Python package (chunked, uncompressed): our reader takes other writers' files.
TEST(Recording, ReadsAnMcapFileOfAnotherWriter) {
  bool complete = false, truncated = true;
  const auto back = read_all(std::filesystem::path(MVALIGN_TEST_DATA) / "golden" / "three_messages.mcap", &complete, &truncated);
  EXPECT_TRUE(complete);
  ASSERT_EQ(back.size(), 3u);
  EXPECT_EQ(back[0].topic, "/mocap");
  EXPECT_EQ(back[1].topic, "/keypoints");
  EXPECT_EQ(back[2].log_time_ns, 1002u);
  for (const auto& m : back)
    EXPECT_TRUE(wire::decode(std::span<const std::uint8_t>(reinterpret_cast<const std::uint8_t*>(m.envelope.data()), m.envelope.size())));
}

}  // namespace
}  // namespace mvalign
