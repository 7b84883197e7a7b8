#include "align/online/sync_clock.hpp"

#include <cmath>
#include <string>

namespace mvalign {

// Messages name the settings keys (align/options_table.cpp).
Status SyncClockOptions::check() const {
  for (const auto& [name, channel] : {std::pair<const char*, int>{"sync.camera_channel", camera_channel}, {"sync.mocap_channel", mocap_channel}})
    if (channel < 0 || channel > 255) return invalid_argument(std::string(name) + " must be in [0, 255]");
  if (camera_channel == mocap_channel) return invalid_argument("sync.camera_channel and sync.mocap_channel must differ");
  if (min_edges < 2 || max_edges < min_edges) return invalid_argument("sync.min_edges must be >= 2 and sync.max_edges >= sync.min_edges");
  return Status::ok();
}

void SyncClock::Channel::refit() {
  // Least squares about the first counter (the sums stay small).
  origin = edges.front().first;
  const std::int64_t t0 = edges.front().second;
  double n = 0, sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (const auto& [counter, t] : edges) {
    const double x = static_cast<double>(counter - origin), y = static_cast<double>(t - t0);
    n += 1, sx += x, sy += y, sxx += x * x, sxy += x * y;
  }
  const double det = n * sxx - sx * sx;
  if (n < 2 || !(std::abs(det) > 0)) return;
  b = (n * sxy - sx * sy) / det;
  a = static_cast<double>(t0) + (sy - b * sx) / n;
  fitted = b > 0;
}

void SyncClock::add(Channel* c, const SyncEvent& e) {
  const auto counter = static_cast<std::int64_t>(e.counter);
  if (!c->edges.empty() && counter <= c->edges.back().first) {  // the box restarted (or a repeat)
    if (counter == c->edges.back().first) return;
    c->edges.clear();
    c->fitted = false;
  }
  // A glitch: more than half a period off the line.
  if (c->fitted && static_cast<int>(c->edges.size()) >= options_.min_edges && std::abs(e.t_ns - c->at(static_cast<double>(counter))) > 0.5 * c->b) {
    ++rejected_;
    return;
  }
  c->edges.emplace_back(counter, e.t_ns);
  while (static_cast<int>(c->edges.size()) > options_.max_edges) c->edges.pop_front();
  c->refit();
}

void SyncClock::feed(const SyncEvent& e) {
  if (!e.rising) return;
  if (e.channel == options_.camera_channel) add(&camera_, e);
  else if (e.channel == options_.mocap_channel) add(&mocap_, e);
}

bool SyncClock::ready() const {
  return camera_.fitted && mocap_.fitted && static_cast<int>(camera_.edges.size()) >= options_.min_edges &&
         static_cast<int>(mocap_.edges.size()) >= options_.min_edges;
}

std::optional<double> SyncClock::mocap_frame_of(std::int64_t video_index) const {
  if (!ready()) return std::nullopt;
  const double t = camera_.at(static_cast<double>(video_index));
  return static_cast<double>(mocap_.origin) + (t - mocap_.a) / mocap_.b;
}

void SyncClock::reset() {
  camera_ = Channel{};
  mocap_ = Channel{};
  rejected_ = 0;
}

}  // namespace mvalign
