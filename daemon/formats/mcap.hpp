// MCAP (https://mcap.dev/spec), the open log container of our session recordings: magic,
// Header, then Schema / Channel / Message records as they happen, and on close a DataEnd, a
// summary (schemas, channels, statistics), summary offsets and the Footer.
//
// Crash safety: every record reaches the kernel in one write(2) as soon as it is written, and
// messages are not chunked, so a file cut off anywhere (a crash, a full disk) keeps every complete
// record; McapReader reads such a file up to its last complete record and says where it stopped.
#pragma once

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "core/status.hpp"

namespace mvalign::mcap {

struct Schema {
  std::uint16_t id = 0;
  std::string name, encoding;          // e.g. "mvalign.proto.Envelope", "flatbuffer"
  std::string data;                    // the schema itself (binary FlatBuffers schema, .bfbs)
};

struct Channel {
  std::uint16_t id = 0, schema_id = 0;
  std::string topic, message_encoding; // e.g. "/mocap", "flatbuffer"
  std::map<std::string, std::string> metadata;
};

struct Message {
  std::uint16_t channel_id = 0;
  std::uint32_t sequence = 0;
  std::uint64_t log_time_ns = 0, publish_time_ns = 0;
  std::string data;
};

class Writer {
 public:
  Writer() = default;
  Writer(Writer&&) noexcept;
  Writer& operator=(Writer&&) noexcept;
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;
  ~Writer();  // closes (writes the summary) if still open

  // Creates (truncates) `path` and writes the magic and Header.
  static Result<Writer> create(const std::filesystem::path& path, const std::string& profile = "",
                               const std::string& library = "mvalign");
  Result<std::uint16_t> add_schema(const std::string& name, const std::string& encoding, const std::string& data);
  Result<std::uint16_t> add_channel(const std::string& topic, std::uint16_t schema_id, const std::string& message_encoding,
                                    const std::map<std::string, std::string>& metadata = {});
  Status write(std::uint16_t channel_id, std::uint64_t log_time_ns, std::span<const std::uint8_t> data,
               std::optional<std::uint64_t> publish_time_ns = std::nullopt);
  // Writes the DataEnd, summary and Footer, and closes; the file is then complete.
  Status close();
  bool is_open() const { return fd_ >= 0; }
  std::uint64_t message_count() const { return message_count_; }
  std::uint64_t bytes_written() const { return offset_; }
  const std::filesystem::path& path() const { return path_; }

 private:
  Status emit(std::uint8_t opcode, const std::string& body);
  int fd_ = -1;
  std::filesystem::path path_;
  std::uint64_t offset_ = 0, message_count_ = 0;
  std::uint64_t first_time_ns_ = 0, last_time_ns_ = 0;
  std::vector<Schema> schemas_;
  std::vector<Channel> channels_;
  std::map<std::uint16_t, std::uint64_t> per_channel_;
  std::map<std::uint16_t, std::uint32_t> sequence_;
};

// Reads records in file order, without the summary (which a cut-off file does not have).
class Reader {
 public:
  static Result<Reader> open(const std::filesystem::path& path);
  // The same over bytes in memory (`name` in messages).
  static Result<Reader> from_bytes(std::string bytes, const std::string& name);
  // The next message, or nullopt at the end (or at a cut-off record: see truncated()).
  Result<std::optional<Message>> next();
  const std::map<std::uint16_t, Schema>& schemas() const { return schemas_; }
  const std::map<std::uint16_t, Channel>& channels() const { return channels_; }
  const Channel* channel(std::uint16_t id) const;
  bool complete() const { return footer_seen_; }    // the file ended with Footer and magic
  bool truncated() const { return truncated_; }     // it was cut off inside a record (!complete() alone: between records)
  std::uint64_t offset() const { return offset_; }  // bytes consumed so far
  const std::filesystem::path& path() const { return path_; }

 private:
  Result<std::optional<Message>> handle(std::uint8_t opcode, const std::string& body);
  static Result<Reader> start(std::unique_ptr<std::istream> in, std::uint64_t size, const std::filesystem::path& name);
  std::filesystem::path path_;
  std::unique_ptr<std::istream> in_;
  std::uint64_t offset_ = 0, size_ = 0;
  bool footer_seen_ = false, truncated_ = false, in_summary_ = false;
  std::map<std::uint16_t, Schema> schemas_;
  std::map<std::uint16_t, Channel> channels_;
  std::vector<Message> chunk_messages_;   // from an uncompressed chunk, handed out in order
  std::size_t chunk_next_ = 0;
};

}  // namespace mvalign::mcap
