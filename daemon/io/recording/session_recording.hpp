// A session recording: every stream of a session (mocap, keypoints, video, sync, ground truth,
// results, status, control) as Envelope messages in one MCAP file, one channel per topic, each
// message stamped with its log time. The Envelope's binary schema rides in the file, so any MCAP
// tool can decode it. Written as it happens; a crash loses at most the record being written.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <span>
#include <string>

#include "core/messages.hpp"
#include "core/status.hpp"
#include "formats/mcap.hpp"
#include "io/transport/topics.hpp"  // the channel names

namespace mvalign::recording {

class Recorder {
 public:
  // `metadata` goes into every channel's metadata (session name, pairing, tool version...).
  static Result<Recorder> create(const std::filesystem::path& path, const std::map<std::string, std::string>& metadata = {});
  // One encoded Envelope on `topic`; channels appear on first use.
  Status record(const std::string& topic, std::uint64_t log_time_ns, std::span<const std::uint8_t> envelope);
  Status record(const Message& message, std::uint64_t log_time_ns);  // encodes it, on transport::topic_of(payload)
  Status close();
  std::uint64_t message_count() const { return writer_.message_count(); }
  std::uint64_t bytes_written() const { return writer_.bytes_written(); }
  const std::filesystem::path& path() const { return writer_.path(); }
  bool is_open() const { return writer_.is_open(); }

 private:
  mcap::Writer writer_;
  std::uint16_t schema_id_ = 0;
  std::map<std::string, std::uint16_t> channels_;
  std::map<std::string, std::string> metadata_;
};

struct RecordedMessage {
  std::string topic;
  std::uint64_t log_time_ns = 0;
  std::string envelope;       // the encoded Envelope (decode with wire::decode)
};

class Player {
 public:
  static Result<Player> open(const std::filesystem::path& path);
  // The next message in file order; nullopt at the end (see complete()/truncated()).
  Result<std::optional<RecordedMessage>> next();
  bool complete() const { return reader_.complete(); }
  bool truncated() const { return reader_.truncated(); }
  const std::filesystem::path& path() const { return reader_.path(); }
  std::uint64_t offset() const { return reader_.offset(); }

 private:
  mcap::Reader reader_;
};

}  // namespace mvalign::recording
