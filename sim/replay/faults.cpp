#include "sim/replay/faults.hpp"

#include <cstdlib>

#include "io/wire/envelope_codec.hpp"

namespace mvalign::sim {
namespace {

bool number(const std::string& s, double* out) {
  char* end = nullptr;
  *out = std::strtod(s.c_str(), &end);
  return !s.empty() && end && *end == '\0' && std::isfinite(*out);
}

// Decodes, changes the header, encodes again (restart: sequence; clock jump: sender time).
bool rewrite(recording::RecordedMessage* m, std::uint64_t seq_offset, std::int64_t shift_ns) {
  Result<Message> decoded = wire::decode(std::span<const std::uint8_t>(reinterpret_cast<const std::uint8_t*>(m->envelope.data()), m->envelope.size()));
  if (!decoded) return false;  // already broken by another fault: leave it
  decoded->header.seq -= std::min(seq_offset, decoded->header.seq);
  decoded->header.t_ns += shift_ns;
  if (auto* k = std::get_if<KeypointFrame>(&decoded->payload)) k->capture_t_ns += shift_ns;
  if (auto* f = std::get_if<MocapFrame>(&decoded->payload)) f->device_t_ns += shift_ns;
  m->envelope = wire::encode(*decoded);
  return true;
}

std::uint64_t seq_of(const recording::RecordedMessage& m) {
  Result<Message> decoded = wire::decode(std::span<const std::uint8_t>(reinterpret_cast<const std::uint8_t*>(m.envelope.data()), m.envelope.size()));
  return decoded ? decoded->header.seq : 0;
}

}  // namespace

std::string fault_help() {
  return "  drop=P            each message lost with probability P\n"
         "  reorder=P         a message swapped with the next one\n"
         "  duplicate=P       a message sent twice\n"
         "  truncate=P        a buffer cut short at a random byte\n"
         "  malformed=P       a few bytes of a buffer overwritten\n"
         "  restart=T         the publisher closes and reopens after T s; sequence numbers start at 0\n"
         "  clockjump=T:D     the senders' clocks jump by D s after T s\n"
         "  stall=TOPIC:T:D   TOPIC sends nothing from T s for D s (what it would have sent is lost)\n"
         "  append @TOPIC to a probability fault to limit it to one topic (drop=0.01@/keypoints)\n";
}

Result<Fault> parse_fault(const std::string& spec) {
  const auto eq = spec.find('=');
  if (eq == std::string::npos) return invalid_argument("fault '" + spec + "': expected KIND=VALUE");
  const std::string kind = spec.substr(0, eq);
  std::string value = spec.substr(eq + 1);
  Fault f{};
  if (const auto at = value.find('@'); at != std::string::npos) {
    f.topic = value.substr(at + 1);
    value = value.substr(0, at);
  }
  const std::pair<const char*, Fault::Kind> probabilistic[] = {
      {"drop", Fault::Kind::kDrop}, {"reorder", Fault::Kind::kReorder}, {"duplicate", Fault::Kind::kDuplicate},
      {"truncate", Fault::Kind::kTruncate}, {"malformed", Fault::Kind::kMalformed}};
  for (const auto& [name, k] : probabilistic) {
    if (kind != name) continue;
    f.kind = k;
    if (!number(value, &f.probability) || f.probability < 0 || f.probability > 1)
      return invalid_argument("fault '" + spec + "': the probability must be a number in [0, 1]");
    return f;
  }
  if (kind == "restart") {
    f.kind = Fault::Kind::kRestart;
    if (!number(value, &f.at_s) || f.at_s < 0) return invalid_argument("fault '" + spec + "': expected restart=SECONDS");
    return f;
  }
  if (kind == "clockjump") {
    f.kind = Fault::Kind::kClockJump;
    const auto colon = value.find(':');
    if (colon == std::string::npos || !number(value.substr(0, colon), &f.at_s) || !number(value.substr(colon + 1), &f.amount_s) || f.at_s < 0)
      return invalid_argument("fault '" + spec + "': expected clockjump=SECONDS:JUMP_SECONDS");
    return f;
  }
  if (kind == "stall") {
    f.kind = Fault::Kind::kStall;
    const auto c1 = value.find(':'), c2 = value.rfind(':');
    if (c1 == std::string::npos || c2 == c1 || !number(value.substr(c1 + 1, c2 - c1 - 1), &f.at_s) ||
        !number(value.substr(c2 + 1), &f.amount_s) || f.at_s < 0 || f.amount_s <= 0)
      return invalid_argument("fault '" + spec + "': expected stall=TOPIC:SECONDS:DURATION_SECONDS");
    f.topic = value.substr(0, c1);
    return f;
  }
  return invalid_argument("fault '" + spec + "': unknown kind '" + kind + "'\n" + fault_help());
}

FaultInjector::FaultInjector(std::vector<Fault> faults, std::uint32_t seed)
    : faults_(std::move(faults)), rng_(seed), fired_(faults_.size(), false) {}

std::vector<recording::RecordedMessage> FaultInjector::feed(recording::RecordedMessage m, bool* restart) {
  *restart = false;
  std::uniform_real_distribution<double> u(0, 1);
  if (!first_ns_) first_ns_ = m.log_time_ns;
  const double t = (m.log_time_ns - *first_ns_) * 1e-9;
  for (std::size_t i = 0; i < faults_.size(); ++i) {
    const Fault& f = faults_[i];
    if (fired_[i] || t < f.at_s) continue;
    if (f.kind == Fault::Kind::kRestart) {
      fired_[i] = true;
      *restart = true;
      restarted_ = true;
      seq_offset_.clear();
      ++counts_.restarts;
    } else if (f.kind == Fault::Kind::kClockJump) {
      fired_[i] = true;
      clock_shift_ns_ += static_cast<std::int64_t>(std::llround(f.amount_s * 1e9));
      ++counts_.clock_jumps;
    }
  }
  for (const Fault& f : faults_) {
    if (f.kind == Fault::Kind::kStall && applies(f, m.topic) && t >= f.at_s && t < f.at_s + f.amount_s) {
      ++counts_.stalled;
      return {};
    }
  }
  if (restarted_) {
    auto it = seq_offset_.find(m.topic);
    if (it == seq_offset_.end()) it = seq_offset_.emplace(m.topic, seq_of(m)).first;
  }
  if ((restarted_ && seq_offset_[m.topic] > 0) || clock_shift_ns_ != 0) rewrite(&m, restarted_ ? seq_offset_[m.topic] : 0, clock_shift_ns_);
  std::vector<recording::RecordedMessage> out;
  bool duplicate = false;
  for (const Fault& f : faults_) {
    if (!applies(f, m.topic) || f.probability <= 0) continue;
    switch (f.kind) {
      case Fault::Kind::kDrop:
        if (u(rng_) < f.probability) {
          ++counts_.dropped;
          return held_ ? std::vector<recording::RecordedMessage>{std::exchange(held_, std::nullopt).value()} : out;
        }
        break;
      case Fault::Kind::kTruncate:
        if (u(rng_) < f.probability && m.envelope.size() > 1) {
          m.envelope.resize(static_cast<std::size_t>(u(rng_) * static_cast<double>(m.envelope.size() - 1)));
          ++counts_.truncated;
        }
        break;
      case Fault::Kind::kMalformed:
        if (u(rng_) < f.probability && !m.envelope.empty()) {
          for (int k = 0; k < 4; ++k) m.envelope[static_cast<std::size_t>(u(rng_) * static_cast<double>(m.envelope.size()))] = static_cast<char>(rng_());
          // Always break the identifier too, so that the buffer is certainly invalid.
          if (m.envelope.size() >= 8) m.envelope[4] = static_cast<char>(m.envelope[4] ^ 0x5a);
          ++counts_.malformed;
        }
        break;
      case Fault::Kind::kDuplicate:
        if (u(rng_) < f.probability) duplicate = true;
        break;
      default:
        break;
    }
  }
  // Reordering holds this message back and lets the next one overtake it.
  bool hold = false;
  for (const Fault& f : faults_)
    if (f.kind == Fault::Kind::kReorder && applies(f, m.topic) && !held_ && u(rng_) < f.probability) hold = true;
  if (held_) {
    out.push_back(m);
    out.push_back(std::exchange(held_, std::nullopt).value());
    ++counts_.reordered;
  } else if (hold) {
    held_ = m;
  } else {
    out.push_back(m);
  }
  if (duplicate && !hold) {
    out.push_back(m);
    ++counts_.duplicated;
  }
  counts_.passed += out.size();
  return out;
}

std::vector<recording::RecordedMessage> FaultInjector::flush() {
  if (!held_) return {};
  ++counts_.passed;
  return {std::exchange(held_, std::nullopt).value()};
}

}  // namespace mvalign::sim
