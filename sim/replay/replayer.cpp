#include "sim/replay/replayer.hpp"

#include <chrono>
#include <cstdio>
#include <thread>
#include <zmq.hpp>

#include "io/transport/publisher.hpp"

namespace mvalign::sim {
namespace {

using Clock = std::chrono::steady_clock;

// An XPUB bound like a mocap server's that keeps messages rather than drop them at the high-water mark.
Result<transport::Publisher> open_publisher(zmq::context_t& ctx, const ReplayOptions& o) {
  return transport::Publisher::open(ctx, {.endpoint = o.endpoint, .send_hwm = o.send_hwm, .keep_all = true, .linger_ms = 2000}, "mvalign-sim");
}

}  // namespace

Status ReplayOptions::check() const {
  if (endpoint.empty()) return invalid_argument("replay endpoint is empty");
  if (!(speed >= 0 && speed <= 1e6)) return invalid_argument("replay speed must be in [0, 1e6] (0: as fast as possible)");
  if (send_hwm < 1) return invalid_argument("replay send_hwm must be >= 1");
  if (!(wait_subscriber_s >= 0 && receiver_timeout_s > 0)) return invalid_argument("replay timeouts must be positive");
  return Status::ok();
}

std::string ReplayReport::to_json() const {
  std::string out = "{\"sent\": {";
  bool first = true;
  for (const auto& [topic, n] : sent) {
    out += (first ? "\"" : ", \"") + topic + "\": " + std::to_string(n);
    first = false;
  }
  char b[512];
  std::snprintf(b, sizeof b,
                "}, \"not_taken\": %llu, \"faults\": {\"passed\": %llu, \"dropped\": %llu, \"reordered\": %llu, \"duplicated\": %llu, "
                "\"truncated\": %llu, \"malformed\": %llu, \"stalled\": %llu, \"restarts\": %d, \"clock_jumps\": %d}, "
                "\"wall_s\": %.3f, \"log_span_s\": %.3f}",
                static_cast<unsigned long long>(not_taken), static_cast<unsigned long long>(faults.passed),
                static_cast<unsigned long long>(faults.dropped), static_cast<unsigned long long>(faults.reordered),
                static_cast<unsigned long long>(faults.duplicated), static_cast<unsigned long long>(faults.truncated),
                static_cast<unsigned long long>(faults.malformed), static_cast<unsigned long long>(faults.stalled), faults.restarts,
                faults.clock_jumps, wall_s, log_span_s);
  return out + b;
}

MessageSource recording_source(recording::Player* player) {
  return [player]() { return player->next(); };
}

MessageSource vector_source(const std::vector<recording::RecordedMessage>* messages) {
  auto at = std::make_shared<std::size_t>(0);
  return [messages, at]() -> Result<std::optional<recording::RecordedMessage>> {
    if (*at >= messages->size()) return std::optional<recording::RecordedMessage>();
    return std::optional<recording::RecordedMessage>((*messages)[(*at)++]);
  };
}

Result<ReplayReport> replay(const MessageSource& next, const ReplayOptions& o) {
  MVALIGN_RETURN_IF_ERROR(o.check());
  ReplayReport report;
  try {
    zmq::context_t ctx(1);
    Result<transport::Publisher> opened = open_publisher(ctx, o);
    if (!opened) return opened.status();
    transport::Publisher pub = std::move(*opened);
    if (!pub.wait_for_subscriber(o.wait_subscriber_s, o.stop))
      return Status(ErrorCode::kFailedPrecondition, o.endpoint + ": no subscriber within " + std::to_string(o.wait_subscriber_s) + " s");
    FaultInjector faults(o.faults, o.seed);
    const Clock::time_point start = Clock::now();
    std::optional<std::uint64_t> first_ns;
    std::uint64_t last_ns = 0;

    auto send = [&](const recording::RecordedMessage& m) -> Status {
      const std::span<const std::uint8_t> bytes(reinterpret_cast<const std::uint8_t*>(m.envelope.data()), m.envelope.size());
      // Timed, a full queue loses the message, as a live source would; as fast as possible, it waits.
      if (pub.send(m.topic, bytes, o.speed > 0 ? 0.0 : o.receiver_timeout_s, o.stop)) {
        ++report.sent[m.topic];
        return Status::ok();
      }
      if (o.speed > 0) {
        ++report.not_taken;
        return Status::ok();
      }
      if (o.stop && *o.stop) return Status::ok();
      return Status(ErrorCode::kFailedPrecondition, o.endpoint + ": the receiver took nothing for " + std::to_string(o.receiver_timeout_s) + " s");
    };

    for (;;) {
      if (o.stop && *o.stop) break;
      Result<std::optional<recording::RecordedMessage>> m = next();
      if (!m) return m.status();
      if (!m->has_value()) break;
      recording::RecordedMessage& msg = **m;
      if (!o.topics.empty() && !o.topics.count(msg.topic)) continue;
      if (!first_ns) first_ns = msg.log_time_ns;
      last_ns = std::max(last_ns, msg.log_time_ns);
      if (o.speed > 0) {
        const double due_s = (msg.log_time_ns - *first_ns) * 1e-9 / o.speed;
        std::this_thread::sleep_until(start + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(due_s)));
      }
      bool restart = false;
      std::vector<recording::RecordedMessage> out = faults.feed(std::move(msg), &restart);
      if (restart) {
        pub.close();
        std::this_thread::sleep_for(std::chrono::milliseconds(300));  // the publisher is down for a moment
        Result<transport::Publisher> again = open_publisher(ctx, o);
        if (!again) return again.status();
        pub = std::move(*again);
        pub.wait_for_subscriber(o.wait_subscriber_s, o.stop);
      }
      for (const auto& x : out) MVALIGN_RETURN_IF_ERROR(send(x));
    }
    for (const auto& x : faults.flush()) MVALIGN_RETURN_IF_ERROR(send(x));
    report.faults = faults.counts();
    report.wall_s = std::chrono::duration<double>(Clock::now() - start).count();
    report.log_span_s = first_ns ? (last_ns - *first_ns) * 1e-9 : 0;
    pub.close();  // linger: what is queued still goes out
  } catch (const zmq::error_t& e) {
    return Status(ErrorCode::kIo, o.endpoint + ": " + e.what());
  }
  return report;
}

}  // namespace mvalign::sim
