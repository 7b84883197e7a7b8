#include "formats/mcap.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <sstream>
#include <string_view>

namespace mvalign::mcap {
namespace {

constexpr char kMagic[] = {'\x89', 'M', 'C', 'A', 'P', '0', '\r', '\n'};
constexpr std::size_t kMagicSize = sizeof kMagic;
enum Op : std::uint8_t {
  kHeader = 0x01, kFooter = 0x02, kSchema = 0x03, kChannel = 0x04, kMessage = 0x05, kChunk = 0x06,
  kStatistics = 0x0B, kSummaryOffset = 0x0E, kDataEnd = 0x0F,
};
constexpr std::uint64_t kMaxRecordBytes = 1ull << 30;  // a record larger than this is corruption

void put_u16(std::string& s, std::uint16_t v) { for (int i = 0; i < 2; ++i) s.push_back(static_cast<char>(v >> (8 * i))); }
void put_u32(std::string& s, std::uint32_t v) { for (int i = 0; i < 4; ++i) s.push_back(static_cast<char>(v >> (8 * i))); }
void put_u64(std::string& s, std::uint64_t v) { for (int i = 0; i < 8; ++i) s.push_back(static_cast<char>(v >> (8 * i))); }
void put_string(std::string& s, std::string_view v) {
  put_u32(s, static_cast<std::uint32_t>(v.size()));
  s.append(v);
}
void put_map(std::string& s, const std::map<std::string, std::string>& m) {
  std::string entries;
  for (const auto& [k, v] : m) {
    put_string(entries, k);
    put_string(entries, v);
  }
  put_string(s, entries);
}

std::string schema_body(const Schema& x) {
  std::string b;
  put_u16(b, x.id);
  put_string(b, x.name);
  put_string(b, x.encoding);
  put_string(b, x.data);
  return b;
}

std::string channel_body(const Channel& c) {
  std::string b;
  put_u16(b, c.id);
  put_u16(b, c.schema_id);
  put_string(b, c.topic);
  put_string(b, c.message_encoding);
  put_map(b, c.metadata);
  return b;
}

// Little-endian reads from a record body; any overrun sets ok = false.
struct Bytes {
  std::string_view s;
  std::size_t pos = 0;
  bool ok = true;
  template <class T>
  T get() {
    if (s.size() - pos < sizeof(T)) { ok = false; pos = s.size(); return 0; }
    std::uint64_t v = 0;
    for (std::size_t i = 0; i < sizeof(T); ++i) v |= static_cast<std::uint64_t>(static_cast<std::uint8_t>(s[pos + i])) << (8 * i);
    pos += sizeof(T);
    return static_cast<T>(v);
  }
  std::string str() {
    const std::uint32_t n = get<std::uint32_t>();
    if (!ok || s.size() - pos < n) { ok = false; return {}; }
    std::string out(s.substr(pos, n));
    pos += n;
    return out;
  }
  std::map<std::string, std::string> map() {
    const std::string text = str();
    Bytes entries{text};
    std::map<std::string, std::string> m;
    while (ok && entries.ok && entries.pos < entries.s.size()) {
      std::string k = entries.str(), v = entries.str();
      if (entries.ok) m.emplace(std::move(k), std::move(v));
    }
    ok = ok && entries.ok;
    return m;
  }
};

Status io_error(const std::filesystem::path& path, const std::string& what) {
  return Status(ErrorCode::kIo, path.string() + ": " + what + ": " + std::strerror(errno));
}

}  // namespace

// ---- Writer ---------------------------------------------------------------------------------

Writer::Writer(Writer&& o) noexcept { *this = std::move(o); }

Writer& Writer::operator=(Writer&& o) noexcept {
  if (this != &o) {
    if (fd_ >= 0) (void)close();
    fd_ = std::exchange(o.fd_, -1);
    path_ = std::move(o.path_);
    offset_ = o.offset_;
    message_count_ = o.message_count_;
    first_time_ns_ = o.first_time_ns_;
    last_time_ns_ = o.last_time_ns_;
    schemas_ = std::move(o.schemas_);
    channels_ = std::move(o.channels_);
    per_channel_ = std::move(o.per_channel_);
    sequence_ = std::move(o.sequence_);
  }
  return *this;
}

Writer::~Writer() {
  if (fd_ >= 0) (void)close();
}

Result<Writer> Writer::create(const std::filesystem::path& path, const std::string& profile, const std::string& library) {
  Writer w;
  w.path_ = path;
  w.fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (w.fd_ < 0) return io_error(path, "cannot create recording");
  std::string head(kMagic, kMagicSize);
  std::string body;
  put_string(body, profile);
  put_string(body, library);
  head.push_back(static_cast<char>(kHeader));
  put_u64(head, body.size());
  head += body;
  if (::write(w.fd_, head.data(), head.size()) != static_cast<ssize_t>(head.size())) return io_error(path, "cannot write");
  w.offset_ = head.size();
  return w;
}

Status Writer::emit(std::uint8_t opcode, const std::string& body) {
  if (fd_ < 0) return Status(ErrorCode::kFailedPrecondition, path_.string() + ": recording is closed");
  std::string record;
  record.reserve(9 + body.size());
  record.push_back(static_cast<char>(opcode));
  put_u64(record, body.size());
  record += body;
  std::size_t done = 0;
  while (done < record.size()) {
    const ssize_t n = ::write(fd_, record.data() + done, record.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {  // a full disk: the file is cut back to its last whole record, readable as it is
      const int err = n < 0 ? errno : ENOSPC;
      if (::ftruncate(fd_, static_cast<off_t>(offset_)) != 0) {}  // nothing more to do if even that fails
      errno = err;
      return io_error(path_, "cannot write record at byte " + std::to_string(offset_ + done));
    }
    done += static_cast<std::size_t>(n);
  }
  offset_ += record.size();
  return Status::ok();
}

Result<std::uint16_t> Writer::add_schema(const std::string& name, const std::string& encoding, const std::string& data) {
  Schema s{static_cast<std::uint16_t>(schemas_.size() + 1), name, encoding, data};
  MVALIGN_RETURN_IF_ERROR(emit(kSchema, schema_body(s)));
  schemas_.push_back(std::move(s));
  return schemas_.back().id;
}

Result<std::uint16_t> Writer::add_channel(const std::string& topic, std::uint16_t schema_id, const std::string& message_encoding,
                                          const std::map<std::string, std::string>& metadata) {
  if (schema_id > schemas_.size()) return invalid_argument("MCAP channel " + topic + ": unknown schema id " + std::to_string(schema_id));
  Channel c{static_cast<std::uint16_t>(channels_.size()), schema_id, topic, message_encoding, metadata};
  MVALIGN_RETURN_IF_ERROR(emit(kChannel, channel_body(c)));
  channels_.push_back(std::move(c));
  return channels_.back().id;
}

Status Writer::write(std::uint16_t channel_id, std::uint64_t log_time_ns, std::span<const std::uint8_t> data,
                     std::optional<std::uint64_t> publish_time_ns) {
  if (channel_id >= channels_.size()) return invalid_argument("MCAP message on unknown channel " + std::to_string(channel_id));
  std::string body;
  body.reserve(22 + data.size());
  put_u16(body, channel_id);
  put_u32(body, sequence_[channel_id]++);
  put_u64(body, log_time_ns);
  put_u64(body, publish_time_ns.value_or(log_time_ns));
  body.append(reinterpret_cast<const char*>(data.data()), data.size());
  MVALIGN_RETURN_IF_ERROR(emit(kMessage, body));
  if (message_count_ == 0 || log_time_ns < first_time_ns_) first_time_ns_ = log_time_ns;
  last_time_ns_ = std::max(last_time_ns_, log_time_ns);
  ++message_count_;
  ++per_channel_[channel_id];
  return Status::ok();
}

Status Writer::close() {
  if (fd_ < 0) return Status::ok();
  std::string data_end;
  put_u32(data_end, 0);  // data section CRC not computed
  Status st = emit(kDataEnd, data_end);
  // Summary: schemas, channels, statistics; then one summary offset per group.
  const std::uint64_t summary_start = offset_;
  struct Group { std::uint8_t opcode; std::uint64_t start, length; };
  std::vector<Group> groups;
  auto group = [&](std::uint8_t opcode, const std::vector<std::string>& bodies) {
    const std::uint64_t start = offset_;
    for (const std::string& b : bodies)
      if (st.is_ok()) st = emit(opcode, b);
    if (!bodies.empty()) groups.push_back({opcode, start, offset_ - start});
  };
  std::vector<std::string> bodies;
  for (const Schema& s : schemas_) bodies.push_back(schema_body(s));
  group(kSchema, bodies);
  bodies.clear();
  for (const Channel& c : channels_) bodies.push_back(channel_body(c));
  group(kChannel, bodies);
  std::string stats;
  put_u64(stats, message_count_);
  put_u16(stats, static_cast<std::uint16_t>(schemas_.size()));
  put_u32(stats, static_cast<std::uint32_t>(channels_.size()));
  put_u32(stats, 0);  // attachments
  put_u32(stats, 0);  // metadata
  put_u32(stats, 0);  // chunks
  put_u64(stats, first_time_ns_);
  put_u64(stats, last_time_ns_);
  std::string counts;
  for (const auto& [id, n] : per_channel_) {
    put_u16(counts, id);
    put_u64(counts, n);
  }
  put_string(stats, counts);
  group(kStatistics, {stats});
  const std::uint64_t summary_offset_start = offset_;
  for (const Group& g : groups) {
    std::string b;
    b.push_back(static_cast<char>(g.opcode));
    put_u64(b, g.start);
    put_u64(b, g.length);
    if (st.is_ok()) st = emit(kSummaryOffset, b);
  }
  std::string footer;
  put_u64(footer, summary_start);
  put_u64(footer, summary_offset_start);
  put_u32(footer, 0);  // summary CRC not computed
  if (st.is_ok()) st = emit(kFooter, footer);
  if (st.is_ok() && ::write(fd_, kMagic, kMagicSize) != static_cast<ssize_t>(kMagicSize)) st = io_error(path_, "cannot write");
  if (st.is_ok() && ::fsync(fd_) != 0) st = io_error(path_, "cannot sync");
  if (::close(fd_) != 0 && st.is_ok()) st = io_error(path_, "cannot close");
  fd_ = -1;
  return st;
}

// ---- Reader ---------------------------------------------------------------------------------

Result<Reader> Reader::open(const std::filesystem::path& path) {
  std::error_code ec;
  const std::uint64_t size = std::filesystem::file_size(path, ec);
  if (ec) return Status(ErrorCode::kIo, path.string() + ": cannot read: " + ec.message());
  auto in = std::make_unique<std::ifstream>(path, std::ios::binary);
  if (!*in) return Status(ErrorCode::kIo, path.string() + ": cannot open");
  return start(std::move(in), size, path);
}

Result<Reader> Reader::from_bytes(std::string bytes, const std::string& name) {
  const std::uint64_t size = bytes.size();
  return start(std::make_unique<std::istringstream>(std::move(bytes)), size, name);
}

Result<Reader> Reader::start(std::unique_ptr<std::istream> in, std::uint64_t size, const std::filesystem::path& name) {
  Reader r;
  r.path_ = name;
  r.size_ = size;
  r.in_ = std::move(in);
  char magic[kMagicSize];
  if (size < kMagicSize || !r.in_->read(magic, kMagicSize) || std::memcmp(magic, kMagic, kMagicSize) != 0)
    return parse_error(name.string() + ": not an MCAP file (no \\x89MCAP0 magic at byte 0)");
  r.offset_ = kMagicSize;
  return r;
}

const Channel* Reader::channel(std::uint16_t id) const {
  auto it = channels_.find(id);
  return it == channels_.end() ? nullptr : &it->second;
}

Result<std::optional<Message>> Reader::next() {
  for (;;) {
    if (chunk_next_ < chunk_messages_.size()) return std::optional<Message>(std::move(chunk_messages_[chunk_next_++]));
    chunk_messages_.clear();
    chunk_next_ = 0;
    if (footer_seen_ || truncated_) return std::optional<Message>();
    char head[9];
    if (size_ - offset_ < 9) {
      truncated_ = offset_ < size_;  // cut off inside a record header
      return std::optional<Message>();
    }
    if (!in_->read(head, 9)) return Status(ErrorCode::kIo, path_.string() + ": read failed at byte " + std::to_string(offset_));
    const std::uint8_t opcode = static_cast<std::uint8_t>(head[0]);
    std::uint64_t length = 0;
    for (int i = 0; i < 8; ++i) length |= static_cast<std::uint64_t>(static_cast<std::uint8_t>(head[1 + i])) << (8 * i);
    if (length > kMaxRecordBytes)
      return parse_error(path_.string() + ": record at byte " + std::to_string(offset_) + " claims " + std::to_string(length) + " bytes");
    if (size_ - offset_ - 9 < length) {  // cut off inside this record: keep what came before
      truncated_ = true;
      return std::optional<Message>();
    }
    std::string body(length, '\0');
    if (!in_->read(body.data(), static_cast<std::streamsize>(length)))
      return Status(ErrorCode::kIo, path_.string() + ": read failed at byte " + std::to_string(offset_));
    const std::uint64_t at = offset_;
    offset_ += 9 + length;
    Result<std::optional<Message>> m = handle(opcode, body);
    if (!m) return Status(m.status().code(), path_.string() + ": record at byte " + std::to_string(at) + ": " + m.status().message());
    if (m->has_value()) return m;
  }
}

Result<std::optional<Message>> Reader::handle(std::uint8_t opcode, const std::string& body) {
  Bytes b{body};
  switch (opcode) {
    case kSchema: {
      Schema s;
      s.id = b.get<std::uint16_t>();
      s.name = b.str();
      s.encoding = b.str();
      s.data = b.str();
      if (!b.ok) return parse_error("malformed Schema record");
      if (!in_summary_) schemas_[s.id] = std::move(s);
      return std::optional<Message>();
    }
    case kChannel: {
      Channel c;
      c.id = b.get<std::uint16_t>();
      c.schema_id = b.get<std::uint16_t>();
      c.topic = b.str();
      c.message_encoding = b.str();
      c.metadata = b.map();
      if (!b.ok) return parse_error("malformed Channel record");
      if (!in_summary_) channels_[c.id] = std::move(c);
      return std::optional<Message>();
    }
    case kMessage: {
      Message m;
      m.channel_id = b.get<std::uint16_t>();
      m.sequence = b.get<std::uint32_t>();
      m.log_time_ns = b.get<std::uint64_t>();
      m.publish_time_ns = b.get<std::uint64_t>();
      if (!b.ok) return parse_error("malformed Message record");
      if (!channels_.count(m.channel_id)) return parse_error("message on channel " + std::to_string(m.channel_id) + " before its Channel record");
      m.data = body.substr(b.pos);
      return std::optional<Message>(std::move(m));
    }
    case kChunk: {
      b.get<std::uint64_t>();
      b.get<std::uint64_t>();
      b.get<std::uint64_t>();
      b.get<std::uint32_t>();
      const std::string compression = b.str();
      const std::uint64_t records_length = b.get<std::uint64_t>();
      if (!b.ok || body.size() - b.pos < records_length) return parse_error("malformed Chunk record");
      if (!compression.empty()) return Status(ErrorCode::kUnsupported, "chunk compressed with \"" + compression + "\": only uncompressed MCAP is read");
      std::string_view records(body.data() + b.pos, records_length);
      while (!records.empty()) {
        if (records.size() < 9) return parse_error("truncated record inside a chunk");
        const std::uint8_t op = static_cast<std::uint8_t>(records[0]);
        std::uint64_t n = 0;
        for (int i = 0; i < 8; ++i) n |= static_cast<std::uint64_t>(static_cast<std::uint8_t>(records[1 + i])) << (8 * i);
        if (records.size() - 9 < n) return parse_error("truncated record inside a chunk");
        Result<std::optional<Message>> inner = handle(op, std::string(records.substr(9, n)));
        if (!inner) return inner.status();
        if (inner->has_value()) chunk_messages_.push_back(std::move(**inner));
        records.remove_prefix(9 + n);
      }
      return std::optional<Message>();
    }
    case kDataEnd:
      in_summary_ = true;
      return std::optional<Message>();
    case kFooter:
      footer_seen_ = true;
      return std::optional<Message>();
    case kHeader:
    default:
      return std::optional<Message>();  // other records carry nothing a replay needs
  }
}

}  // namespace mvalign::mcap
