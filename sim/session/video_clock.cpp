#include "sim/session/video_clock.hpp"

#include <cmath>
#include <random>

namespace mvalign::sim {

Status VideoClockOptions::check() const {
  if (!(rate_hz >= 1 && rate_hz <= 1000)) return invalid_argument("video rate_hz must be in [1, 1000]");
  if (!(duration_s >= 0)) return invalid_argument("video duration_s must be >= 0");
  if (!(std::abs(drift_ppm) < 10000)) return invalid_argument("video drift_ppm must be within +-10000");
  if (!(jitter_s >= 0 && jitter_s < 0.5 / rate_hz)) return invalid_argument("video jitter_s must be in [0, half a frame)");
  if (!(drop_probability >= 0 && drop_probability < 0.5)) return invalid_argument("video drop_probability must be in [0, 0.5)");
  if (!(duplicate_probability >= 0 && duplicate_probability < 0.5)) return invalid_argument("video duplicate_probability must be in [0, 0.5)");
  return Status::ok();
}

std::vector<DeliveredFrame> deliver_frames(const VideoClockOptions& o, double end_s, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  std::normal_distribution<double> jitter(0, o.jitter_s);
  const double last = o.duration_s > 0 ? o.start_s + o.duration_s : end_s;
  // A camera running fast by `drift_ppm` captures its nominal frame period in less true time.
  const double period_s = 1 / (o.rate_hz * (1 + o.drift_ppm * 1e-6));
  std::vector<DeliveredFrame> out;
  std::uint32_t dropped = 0;
  for (std::int64_t capture = 0;; ++capture) {
    const double t = o.start_s + capture * period_s;
    if (t > last) break;
    if (o.drop_probability > 0 && u(rng) < o.drop_probability) {
      ++dropped;
      continue;
    }
    DeliveredFrame f;
    f.index = static_cast<std::int64_t>(out.size());
    f.capture = capture;
    f.true_time_s = t;
    // The camera stamps in its own (nominal-rate) clock.
    f.stamp_ns = o.clock_origin_ns + static_cast<std::int64_t>(std::llround((capture / o.rate_hz + (o.jitter_s > 0 ? jitter(rng) : 0)) * 1e9));
    f.dropped_before = dropped;
    dropped = 0;
    out.push_back(f);
    if (o.duplicate_probability > 0 && u(rng) < o.duplicate_probability) {
      DeliveredFrame again = f;
      again.index = static_cast<std::int64_t>(out.size());
      again.dropped_before = 0;
      again.duplicate = true;
      out.push_back(again);
    }
  }
  return out;
}

}  // namespace mvalign::sim
