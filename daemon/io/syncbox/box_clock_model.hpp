// The sync box's clock on the host's: host = offset + rate x box, fitted to ping round trips.
//
// A ping leaves the host at t0 and its pong comes back at t3; the box stamped its arrival (rx)
// and the pong's departure (tx). The box's midpoint (rx + tx) / 2 happened at the host's
// midpoint (t0 + t3) / 2, give or take half the time the bytes spent on the wire, w =
// ((t3 - t0) - (tx - rx)) / 2: a bound, not noise. So the model keeps the recent round trips, drops
// those much slower than the fastest (queued behind other traffic: their midpoints are biased),
// and fits a line to the rest. Its uncertainty at a box time is the fit's standard error there
// (growing away from the samples: extrapolation) with the fastest half-width as a floor.
// Pure: fed samples, asked for conversions.
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <optional>

namespace mvalign {

struct BoxClockOptions {
  double window_s = 120;          // round trips older than this leave the fit [s of box time]
  std::size_t max_samples = 512;
  double keep_slower_than_fastest = 3;  // a round trip whose half-width is > this x the fastest's is not fitted
  double max_half_width_s = 0.05;       // slower than this: not a usable round trip at all [s]
};

struct PingSample {
  std::int64_t host_sent_ns = 0, host_received_ns = 0;  // t0, t3 on the host's clock [ns]
  std::int64_t box_received_ns = 0, box_sent_ns = 0;    // rx, tx on the box's clock [ns]
};

struct HostTime {
  std::int64_t host_ns = 0;
  std::int64_t uncertainty_ns = 0;  // one standard error, floored at the best round trip's bound / 2
};

class BoxClockModel {
 public:
  explicit BoxClockModel(const BoxClockOptions& options = {}) : options_(options) {}
  // False (and not used) when the round trip is impossible (t3 < t0, tx < rx) or too slow.
  bool add(const PingSample& s);
  bool ready() const { return fitted_; }
  std::optional<HostTime> host_of(std::int64_t box_ns) const;
  double rate() const { return rate_; }            // host ns per box ns (1 + drift)
  double drift_ppm() const { return (rate_ - 1) * 1e6; }
  std::size_t samples() const { return samples_.size(); }
  std::int64_t best_half_width_ns() const { return best_half_width_ns_; }
  void reset();

 private:
  struct Sample {
    std::int64_t box_mid_ns, host_mid_ns, half_width_ns;
  };
  void refit();

  BoxClockOptions options_;
  std::deque<Sample> samples_;
  bool fitted_ = false;
  std::int64_t box_ref_ns_ = 0, host_ref_ns_ = 0;  // the fit's origin (the kept samples' means)
  double rate_ = 1, residual_ns_ = 0, sxx_ = 0;
  std::size_t fitted_count_ = 0;
  std::int64_t best_half_width_ns_ = 0;
};

}  // namespace mvalign
