#include "io/syncbox/box_clock_model.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

namespace mvalign {

constexpr double kMinSpreadNs2 = 1e18;  // 1 s^2 in ns^2

bool BoxClockModel::add(const PingSample& s) {
  const std::int64_t round_trip = s.host_received_ns - s.host_sent_ns, held = s.box_sent_ns - s.box_received_ns;
  if (round_trip < 0 || held < 0 || held > round_trip) return false;
  const std::int64_t half_width = (round_trip - held) / 2;
  if (half_width > static_cast<std::int64_t>(options_.max_half_width_s * 1e9)) return false;
  const std::int64_t box_mid = s.box_received_ns + held / 2, host_mid = s.host_sent_ns + round_trip / 2;
  if (!samples_.empty() && box_mid <= samples_.back().box_mid_ns) reset();  // the box restarted (its clock went back)
  samples_.push_back({box_mid, host_mid, half_width});
  const std::int64_t oldest = box_mid - static_cast<std::int64_t>(options_.window_s * 1e9);
  while (samples_.size() > options_.max_samples || (samples_.size() > 2 && samples_.front().box_mid_ns < oldest)) samples_.pop_front();
  refit();
  return true;
}

void BoxClockModel::refit() {
  std::int64_t best = samples_.front().half_width_ns;
  for (const Sample& s : samples_) best = std::min(best, s.half_width_ns);
  best_half_width_ns_ = best;
  // Fitted: round trips within a few times the fastest, and never fewer than the faster half (on
  // a link whose every trip is slow, the fastest alone are too few to give the rate).
  std::vector<std::int64_t> widths;
  for (const Sample& s : samples_) widths.push_back(s.half_width_ns);
  std::nth_element(widths.begin(), widths.begin() + static_cast<std::ptrdiff_t>(widths.size() / 2), widths.end());
  const double median = static_cast<double>(widths[widths.size() / 2]);
  const double keep_below = std::max({1000.0, options_.keep_slower_than_fastest * static_cast<double>(best), median});
  std::vector<const Sample*> kept;  // the round trips fast enough to fit (the fastest always is)
  for (const Sample& s : samples_)
    if (static_cast<double>(s.half_width_ns) <= keep_below) kept.push_back(&s);
  // Means about the first kept sample (differences stay small: doubles keep them to the ns).
  const Sample& origin = *kept.front();
  const double n = static_cast<double>(kept.size());
  double mx = 0, my = 0;
  for (const Sample* s : kept) {
    mx += static_cast<double>(s->box_mid_ns - origin.box_mid_ns);
    my += static_cast<double>(s->host_mid_ns - origin.host_mid_ns);
  }
  mx /= n;
  my /= n;
  double sxx = 0, sxy = 0;
  for (const Sample* s : kept) {
    const double dx = static_cast<double>(s->box_mid_ns - origin.box_mid_ns) - mx, dy = static_cast<double>(s->host_mid_ns - origin.host_mid_ns) - my;
    sxx += dx * dx;
    sxy += dx * dy;
  }
  box_ref_ns_ = origin.box_mid_ns + static_cast<std::int64_t>(std::llround(mx));
  host_ref_ns_ = origin.host_mid_ns + static_cast<std::int64_t>(std::llround(my));
  // One round trip gives the offset only; the rate needs samples spread in time (a sum of squared
  // deviations of at least 1 s^2, e.g. two samples 1.4 s apart).
  rate_ = sxx > kMinSpreadNs2 ? sxy / sxx : 1.0;
  double ss = 0;
  for (const Sample* s : kept) {
    const double r = static_cast<double>(s->host_mid_ns - host_ref_ns_) - rate_ * static_cast<double>(s->box_mid_ns - box_ref_ns_);
    ss += r * r;
  }
  residual_ns_ = kept.size() > 2 ? std::sqrt(ss / (n - 2)) : static_cast<double>(best);
  sxx_ = sxx;
  fitted_count_ = kept.size();
  fitted_ = true;
}

std::optional<HostTime> BoxClockModel::host_of(std::int64_t box_ns) const {
  if (!fitted_) return std::nullopt;
  const double dx = static_cast<double>(box_ns - box_ref_ns_);
  const double n = static_cast<double>(fitted_count_);
  double se = residual_ns_ * std::sqrt(1 / n + (sxx_ > 0 ? dx * dx / sxx_ : 0));
  if (sxx_ <= kMinSpreadNs2) se += 100e-6 * std::abs(dx);  // no rate yet: a crystal's 100 ppm
  se = std::max(se, static_cast<double>(best_half_width_ns_) / 2);
  // in integers about the origin: host clocks count ~1e15 ns, past what a double holds to the ns
  return HostTime{host_ref_ns_ + static_cast<std::int64_t>(std::llround(rate_ * dx)), static_cast<std::int64_t>(std::llround(se))};
}

void BoxClockModel::reset() {
  samples_.clear();
  fitted_ = false;
  rate_ = 1;
  residual_ns_ = sxx_ = 0;
  fitted_count_ = 0;
}

}  // namespace mvalign
