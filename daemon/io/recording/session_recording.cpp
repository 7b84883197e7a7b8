#include "io/recording/session_recording.hpp"

#include "io/wire/envelope_codec.hpp"

namespace mvalign::proto_schema {
extern const unsigned char kBfbs[];
extern const std::size_t kBfbsSize;
}  // namespace mvalign::proto_schema

namespace mvalign::recording {

Result<Recorder> Recorder::create(const std::filesystem::path& path, const std::map<std::string, std::string>& metadata) {
  Result<mcap::Writer> w = mcap::Writer::create(path);
  if (!w) return w.status();
  Recorder r;
  r.writer_ = std::move(*w);
  r.metadata_ = metadata;
  const std::string schema(reinterpret_cast<const char*>(proto_schema::kBfbs), proto_schema::kBfbsSize);
  Result<std::uint16_t> id = r.writer_.add_schema("mvalign.proto.Envelope", "flatbuffer", schema);
  if (!id) return id.status();
  r.schema_id_ = *id;
  return r;
}

Status Recorder::record(const std::string& topic, std::uint64_t log_time_ns, std::span<const std::uint8_t> envelope) {
  auto it = channels_.find(topic);
  if (it == channels_.end()) {
    Result<std::uint16_t> id = writer_.add_channel(topic, schema_id_, "flatbuffer", metadata_);
    if (!id) return id.status();
    it = channels_.emplace(topic, *id).first;
  }
  return writer_.write(it->second, log_time_ns, envelope);
}

Status Recorder::record(const Message& message, std::uint64_t log_time_ns) {
  const std::string bytes = wire::encode(message);
  return record(transport::topic_of(message.payload), log_time_ns,
                std::span<const std::uint8_t>(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()));
}

Status Recorder::close() { return writer_.close(); }

Result<Player> Player::open(const std::filesystem::path& path) {
  Result<mcap::Reader> r = mcap::Reader::open(path);
  if (!r) return r.status();
  Player p;
  p.reader_ = std::move(*r);
  return p;
}

Result<std::optional<RecordedMessage>> Player::next() {
  Result<std::optional<mcap::Message>> m = reader_.next();
  if (!m) return m.status();
  if (!m->has_value()) return std::optional<RecordedMessage>();
  const mcap::Channel* c = reader_.channel((*m)->channel_id);
  return std::optional<RecordedMessage>(RecordedMessage{c ? c->topic : std::string(), (*m)->log_time_ns, std::move((*m)->data)});
}

}  // namespace mvalign::recording
