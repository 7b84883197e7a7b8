#include "align/online/sync_clock.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <string>

namespace mvalign {

namespace {
// "auto" -> nullopt; an integer -> it.
Status parse_offset(const std::string& text, const char* name, std::optional<std::int64_t>* out) {
  out->reset();
  if (text == "auto") return Status::ok();
  std::int64_t v = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (ec != std::errc() || end != text.data() + text.size()) return invalid_argument(std::string(name) + " must be auto or an integer, not '" + text + "'");
  *out = v;
  return Status::ok();
}
}  // namespace

const char* offset_source_name(OffsetSource s) {
  switch (s) {
    case OffsetSource::kSet: return "set";
    case OffsetSource::kLedCode: return "led code";
    case OffsetSource::kHostTimes: return "host times";
    default: return "unknown";
  }
}

// Messages name the settings keys (align/options_table.cpp).
Status SyncClockOptions::check() const {
  for (const auto& [name, channel] : {std::pair<const char*, int>{"sync.camera_channel", camera_channel}, {"sync.mocap_channel", mocap_channel}})
    if (channel < 0 || channel > 255) return invalid_argument(std::string(name) + " must be in [0, 255]");
  if (camera_channel == mocap_channel) return invalid_argument("sync.camera_channel and sync.mocap_channel must differ");
  if (min_edges < 2 || max_edges < min_edges) return invalid_argument("sync.min_edges must be >= 2 and sync.max_edges >= sync.min_edges");
  std::optional<std::int64_t> unused;
  MVALIGN_RETURN_IF_ERROR(parse_offset(camera_offset, "sync.camera_offset", &unused));
  MVALIGN_RETURN_IF_ERROR(parse_offset(mocap_offset, "sync.mocap_offset", &unused));
  if (!(std::abs(camera_latency_s) < 10 && std::abs(mocap_latency_s) < 10)) return invalid_argument("sync.camera_latency_s and sync.mocap_latency_s must be within 10 s");
  MVALIGN_RETURN_IF_ERROR(led.check());
  return vote.check();
}

SyncClock::SyncClock(const SyncClockOptions& options)
    : options_(options), led_(options.led), camera_votes_(options.vote), mocap_votes_(options.vote) {
  // Unchecked options leave the offsets to be learnt.
  (void)parse_offset(options.camera_offset, "", &set_camera_offset_);
  (void)parse_offset(options.mocap_offset, "", &set_mocap_offset_);
}

void SyncClock::Line::add(std::int64_t counter, std::int64_t t_ns, int max_points) {
  points.emplace_back(counter, t_ns);
  while (static_cast<int>(points.size()) > max_points) points.pop_front();
  // Least squares about the first counter (the sums stay small).
  origin = points.front().first;
  const std::int64_t t0 = points.front().second;
  double n = 0, sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (const auto& [c, t] : points) {
    const double x = static_cast<double>(c - origin), y = static_cast<double>(t - t0);
    n += 1, sx += x, sy += y, sxx += x * x, sxy += x * y;
  }
  const double det = n * sxx - sx * sx;
  if (n < 2 || !(std::abs(det) > 0)) return;
  b = (n * sxy - sx * sy) / det;
  a = static_cast<double>(t0) + (sy - b * sx) / n;
  fitted = b > 0;
}

void SyncClock::restart(bool is_camera) {
  (is_camera ? camera_ : mocap_) = Channel{};
  (is_camera ? camera_votes_ : mocap_votes_).reset();
  if (is_camera) led_.reset();
}

void SyncClock::add(Channel* c, const SyncEvent& e, bool is_camera) {
  const auto counter = static_cast<std::int64_t>(e.counter);
  if (!c->box.points.empty() && counter <= c->box.points.back().first) {  // the box restarted (or a repeat)
    if (counter == c->box.points.back().first) return;
    restart(is_camera);
  }
  // A glitch: more than half a period off the line.
  if (c->ready(options_.min_edges) && std::abs(e.t_ns - c->box.at(static_cast<double>(counter))) > 0.5 * c->box.b) {
    ++rejected_;
    return;
  }
  c->box.add(counter, e.t_ns, options_.max_edges);
  if (e.host_uncertainty_ns < 0) return;
  if (e.host_clock != c->host_clock) c->host = Line{}, c->host_clock = e.host_clock;
  c->host.add(counter, e.host_t_ns, options_.max_edges);
}

void SyncClock::feed(const SyncEvent& e) {
  if (!e.rising) return;
  if (e.channel == options_.camera_channel) add(&camera_, e, true);
  else if (e.channel == options_.mocap_channel) add(&mocap_, e, false);
}

void SyncClock::feed_video(std::int64_t video_index, std::int64_t t_ns, ClockSource clock, float led_level) {
  if (set_camera_offset_) return;
  if (led_level >= 0 && std::isfinite(led_level)) {
    led_.feed(video_index, led_level);
    last_led_frame_ = video_index;
  }
  if (clock != ClockSource::kUnknown && clock == camera_.host_clock && camera_.host.fitted)
    camera_votes_.vote(video_index, camera_.host.counter_at(static_cast<double>(t_ns) - options_.camera_latency_s * 1e9));
}

void SyncClock::feed_mocap(std::int64_t frame_number, std::int64_t arrival_t_ns, ClockSource clock, double reported_latency_s) {
  if (set_mocap_offset_ || clock == ClockSource::kUnknown || clock != mocap_.host_clock || !mocap_.host.fitted) return;
  const double latency_s = (std::isfinite(reported_latency_s) && reported_latency_s > 0 ? reported_latency_s : 0) + options_.mocap_latency_s;
  mocap_votes_.vote(frame_number, mocap_.host.counter_at(static_cast<double>(arrival_t_ns) - latency_s * 1e9));
}

std::optional<std::int64_t> SyncClock::camera_offset() const {
  if (set_camera_offset_) return set_camera_offset_;
  // The LED's pulse index is the camera channel's counter, known modulo the code's period: the
  // turn that puts the frame read last nearest the channel's latest edge.
  if (const auto phase = led_.phase(); phase && !camera_.box.points.empty()) {
    const double turns = std::round(static_cast<double>(camera_.box.points.back().first - last_led_frame_ - *phase) / kLedCodePeriod);
    return *phase + static_cast<std::int64_t>(turns) * kLedCodePeriod;
  }
  return camera_votes_.offset();
}

std::optional<std::int64_t> SyncClock::mocap_offset() const { return set_mocap_offset_ ? set_mocap_offset_ : mocap_votes_.offset(); }

OffsetSource SyncClock::camera_offset_source() const {
  if (set_camera_offset_) return OffsetSource::kSet;
  if (led_.phase() && !camera_.box.points.empty()) return OffsetSource::kLedCode;
  return camera_votes_.offset() ? OffsetSource::kHostTimes : OffsetSource::kUnknown;
}

OffsetSource SyncClock::mocap_offset_source() const {
  if (set_mocap_offset_) return OffsetSource::kSet;
  return mocap_votes_.offset() ? OffsetSource::kHostTimes : OffsetSource::kUnknown;
}

bool SyncClock::ready() const {
  return camera_.ready(options_.min_edges) && mocap_.ready(options_.min_edges) && camera_offset() && mocap_offset();
}

std::optional<double> SyncClock::mocap_frame_of(std::int64_t video_index) const {
  if (!ready()) return std::nullopt;
  const double t = camera_.box.at(static_cast<double>(video_index + *camera_offset()));
  return mocap_.box.counter_at(t) - static_cast<double>(*mocap_offset());
}

std::string SyncClock::describe() const {
  auto part = [](const char* name, std::optional<std::int64_t> offset, OffsetSource source, const std::string& detail) {
    std::string s = std::string(name) + " offset ";
    s += offset ? (*offset >= 0 ? "+" : "") + std::to_string(*offset) + " (" + offset_source_name(source) + ")" : "unknown (" + detail + ")";
    return s;
  };
  auto votes = [](const CounterVote& v, ClockSource clock) {
    if (clock == ClockSource::kUnknown) return std::string("the box's edges carry no host time");
    if (v.votes() == 0) return std::string("no frames stamped on the box's host clock") + (v.off_edge() ? ", all between edges: latency wrong?" : "");
    char b[96];
    std::snprintf(b, sizeof b, "%llu votes, %.0f %% agree", static_cast<unsigned long long>(v.votes()), v.share() * 100);
    return std::string(b);
  };
  std::string camera_detail = votes(camera_votes_, camera_.host_clock);
  if (led_.agreement() > 0) camera_detail = "LED code " + std::to_string(static_cast<int>(led_.agreement() * 100)) + " % agree; " + camera_detail;
  return "sync box: " + part("camera", camera_offset(), camera_offset_source(), camera_detail) + ", " +
         part("mocap", mocap_offset(), mocap_offset_source(), votes(mocap_votes_, mocap_.host_clock)) +
         (rejected_ ? ", " + std::to_string(rejected_) + " edges rejected" : "");
}

void SyncClock::reset() {
  restart(true);
  restart(false);
  rejected_ = 0;
}

}  // namespace mvalign
