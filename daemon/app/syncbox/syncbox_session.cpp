#include "app/syncbox/syncbox_session.hpp"

#include <chrono>
#include <cstdio>
#include <sstream>
#include <thread>
#include <zmq.hpp>

#include "io/transport/publisher.hpp"

namespace mvalign::syncbox_app {
namespace {

void add(DecoderCounters* sum, const DecoderCounters& c) {
  sum->frames += c.frames;
  sum->bad_crc += c.bad_crc;
  sum->too_long += c.too_long;
  sum->bad_framing += c.bad_framing;
  sum->bad_payload += c.bad_payload;
  sum->unknown_type += c.unknown_type;
  sum->seq_gaps += c.seq_gaps;
  sum->frames_lost += c.frames_lost;
  sum->edges += c.edges;
  sum->edges_dropped_by_box += c.edges_dropped_by_box;
  sum->counter_gaps += c.counter_gaps;
}

class Session {
 public:
  Session(const SyncBoxConfig& config, SyncBoxLinkOptions link_options, transport::Publisher* pub)
      : config_(config), link_options_(std::move(link_options)), pub_(pub), arrival_(watch_arrivals(config.device)) {
    report_.device = config.device;
  }

  SyncBoxReport run(const std::atomic<bool>& stop) {
    const std::int64_t end = config_.max_seconds > 0 ? started_ + static_cast<std::int64_t>(config_.max_seconds * 1e9) : INT64_MAX;
    auto done = [&] { return stop || transport::monotonic_ns() >= end; };
    while (!done()) {
      Result<std::unique_ptr<ByteTransport>> t = open_byte_transport(config_.device);
      if (!t) {
        waiting(t.status().message(), done);
        continue;
      }
      SyncBoxLink link(t->get(), link_options_, transport::monotonic_ns, ClockSource::kHostMonotonic);
      if (Status st = link.start(); !st) {
        ++report_.failed_starts;
        waiting(st.message(), done);
        continue;
      }
      ++report_.sessions;
      state_ = "connected to " + config_.device + " (box " + std::to_string(link.hello().box_id) + ", protocol " +
               std::to_string(link.hello().protocol_version) + ", clock " + std::to_string(link.hello().timer_hz) + " Hz)";
      std::fprintf(stderr, "mvalign-syncbox: %s\n", state_.c_str());
      last_problem_.clear();
      live_ = &link;
      std::vector<SyncEvent> events;
      Status st;
      while (!done() && st) {
        events.clear();
        st = link.poll(50, &events);
        for (const SyncEvent& e : events) publish(e);
        status_if_due(false);
      }
      live_ = nullptr;
      if (st) (void)link.stop();  // asked to stop: leave the box idle
      add(&report_.decoded, link.counters());
      report_.box_errors += link.box_errors();
      report_.drift_ppm = link.clock().drift_ppm();
      report_.best_half_width_us = static_cast<double>(link.clock().best_half_width_ns()) / 1000;
      if (!st) {
        ++report_.losses;
        state_ = "box lost: " + st.message() + " (looking for it again)";
        std::fprintf(stderr, "mvalign-syncbox: %s\n", state_.c_str());
      }
    }
    status_if_due(true);
    report_.dropped_by_publisher = pub_->dropped();
    return report_;
  }

 private:
  void publish(const SyncEvent& e) {
    const std::int64_t t = e.host_uncertainty_ns >= 0 ? e.host_t_ns : transport::monotonic_ns();
    if (!pub_->publish(e, t, ClockSource::kHostMonotonic).empty()) ++report_.published;
  }

  // Until the retry period is over, or at once when a USB box arrives (hotplug).
  template <class Done>
  void waiting(const std::string& why, Done done) {
    if (why != last_problem_)
      std::fprintf(stderr, "mvalign-syncbox: %s (trying again every %.1f s%s)\n", why.c_str(), config_.reopen_every_s,
                   arrival_->hotplug() ? " and when it is plugged in" : "");
    last_problem_ = why;
    state_ = "waiting for the box: " + why;
    const std::int64_t until = transport::monotonic_ns() + static_cast<std::int64_t>(config_.reopen_every_s * 1e9);
    while (!done() && transport::monotonic_ns() < until) {
      status_if_due(false);
      if (arrival_->wait(20)) {
        ++report_.arrivals;
        std::fprintf(stderr, "mvalign-syncbox: %s plugged in\n", config_.device.c_str());
        return;
      }
    }
  }

  void status_if_due(bool final) {
    const std::int64_t now = transport::monotonic_ns();
    if (!final && now < next_status_) return;
    next_status_ = now + static_cast<std::int64_t>(config_.status_period_s * 1e9);
    DaemonStatus s;
    s.state = final ? DaemonState::kStopped : live_ ? DaemonState::kTracking : DaemonState::kAcquiring;
    s.uptime_s = static_cast<double>(now - started_) * 1e-9;
    StreamStats stream;
    stream.name = "sync";
    stream.received = report_.published;
    stream.stalled = !live_;
    stream.last_t_ns = now;
    std::string message = state_;
    if (live_) {
      const DecoderCounters& c = live_->counters();
      stream.dropped = c.counter_gaps;
      stream.rejected = c.bad();
      message += "; " + c.describe() + "; clock drift " + std::to_string(live_->clock().drift_ppm()) + " ppm";
    }
    s.streams.push_back(stream);
    s.message = message;
    (void)pub_->publish(s, transport::realtime_ns(), ClockSource::kHostRealtime);
  }

  const SyncBoxConfig& config_;
  const SyncBoxLinkOptions link_options_;
  transport::Publisher* pub_;
  SyncBoxReport report_;
  const std::int64_t started_ = transport::monotonic_ns();
  std::int64_t next_status_ = 0;
  std::string state_ = "starting", last_problem_;
  const SyncBoxLink* live_ = nullptr;  // the session in progress; none: waiting for the box
  std::unique_ptr<DeviceArrival> arrival_;
};

}  // namespace

std::string SyncBoxReport::to_json() const {
  std::ostringstream j;
  j << "{\"device\": \"" << device << "\", \"sessions\": " << sessions << ", \"losses\": " << losses << ", \"failed_starts\": " << failed_starts
    << ", \"arrivals\": " << arrivals
    << ", \"published\": " << published << ", \"dropped_by_publisher\": " << dropped_by_publisher << ", \"frames\": " << decoded.frames
    << ", \"edges\": " << decoded.edges << ", \"bad_frames\": " << decoded.bad() << ", \"frames_lost\": " << decoded.frames_lost
    << ", \"edges_dropped_by_box\": " << decoded.edges_dropped_by_box << ", \"counter_gaps\": " << decoded.counter_gaps
    << ", \"box_errors\": " << box_errors << ", \"drift_ppm\": " << drift_ppm << ", \"best_half_width_us\": " << best_half_width_us << "}";
  return j.str();
}

Result<SyncBoxReport> run_syncbox(const SyncBoxConfig& config, const std::atomic<bool>& stop) {
  zmq::context_t ctx(1);
  transport::PublisherOptions po;
  po.endpoint = config.publish;
  Result<transport::Publisher> pub = transport::Publisher::open(ctx, po, config.source);
  if (!pub) return pub.status().with_context("syncbox.publish");
  Result<SyncBoxLinkOptions> link = config.link_options();
  if (!link) return link.status();
  Session session(config, *link, &*pub);
  SyncBoxReport r = session.run(stop);
  pub->close();
  return r;
}

}  // namespace mvalign::syncbox_app
