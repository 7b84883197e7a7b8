#include "align/online/linear_warp_lock.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include "align/pipeline/warp_tools.hpp"

namespace mvalign {

namespace {

struct Line {
  double a = 0, b = 1;  // y = a + b x
};

// Least squares over the points with keep[k] (the slope stays 1 when x does not vary).
Line fit_line(const std::vector<double>& x, const std::vector<double>& y, const std::vector<char>& keep) {
  double n = 0, sx = 0, sy = 0;
  for (std::size_t k = 0; k < x.size(); ++k)
    if (keep[k]) { n += 1; sx += x[k]; sy += y[k]; }
  Line l;
  if (n < 2) return l;
  const double mx = sx / n, my = sy / n;
  double sxx = 0, sxy = 0;
  for (std::size_t k = 0; k < x.size(); ++k)
    if (keep[k]) { sxx += (x[k] - mx) * (x[k] - mx); sxy += (x[k] - mx) * (y[k] - my); }
  if (sxx > 0) l.b = sxy / sxx;
  l.a = my - l.b * mx;
  return l;
}

}  // namespace

Status LinearWarpLockOptions::check() const {
  if (!(min_span_s > 0 && fit_s >= min_span_s)) return invalid_argument("warp lock: fit_s >= min_span_s > 0");
  if (!(max_residual_s > 0 && outlier_s >= 0 && unlock_s > 0 && unlock_window_s > 0)) return invalid_argument("warp lock: max_residual_s, unlock_s, unlock_window_s > 0, outlier_s >= 0");
  if (!(max_rate_error > 0 && max_rate_error < 1)) return invalid_argument("warp lock: max_rate_error in (0, 1)");
  if (!(min_inlier_share > 0 && min_inlier_share <= 1)) return invalid_argument("warp lock: min_inlier_share in (0, 1]");
  if (!(video_rate_hz > 0)) return invalid_argument("warp lock: video_rate_hz > 0");
  return Status::ok();
}

void LinearWarpLock::add_evidence(std::int64_t index, double mocap_time_s) {
  if (!options_.enabled || !std::isfinite(mocap_time_s)) return;
  if (!evidence_.empty() && index <= evidence_.back().first) return;  // in order only
  evidence_.emplace_back(index, mocap_time_s);
  const auto keep = static_cast<std::int64_t>(options_.fit_s * options_.video_rate_hz);
  while (evidence_.front().first < index - keep) evidence_.pop_front();
}

void LinearWarpLock::refit() {
  const double rate_hz = options_.video_rate_hz;
  if (evidence_.size() < 10) {
    locked_ = false;
    return;
  }
  // Seconds from the first point, both ways, for precision.
  const std::int64_t i0 = evidence_.front().first;
  const double t0 = evidence_.front().second;
  std::vector<double> x, y;
  x.reserve(evidence_.size());
  y.reserve(evidence_.size());
  for (const auto& [index, t] : evidence_) {
    x.push_back(static_cast<double>(index - i0) / rate_hz);
    y.push_back(t - t0);
  }
  std::vector<char> keep(x.size(), 1);
  std::vector<double> r(x.size());
  Line l;
  double sd = 0;
  // Least squares, then again on the points within 3 robust sd (at least outlier_s) of it.
  for (int pass = 0; pass < 3; ++pass) {
    l = fit_line(x, y, keep);
    for (std::size_t k = 0; k < x.size(); ++k) r[k] = y[k] - (l.a + l.b * x[k]);
    std::vector<double> kept;
    for (std::size_t k = 0; k < x.size(); ++k)
      if (keep[k]) kept.push_back(std::abs(r[k]));
    sd = 1.4826 * median_of(std::move(kept));
    const double cut = std::max(3 * sd, options_.outlier_s);
    for (std::size_t k = 0; k < x.size(); ++k) keep[k] = std::abs(r[k]) <= cut;
  }
  const double share = static_cast<double>(std::count(keep.begin(), keep.end(), 1)) / static_cast<double>(keep.size());
  const double span_s = x.back();
  i0_ = i0;
  t0_ = t0 + l.a;
  rate_ = l.b;
  residual_s_ = sd;
  // Once locked, a little more scatter is allowed (a slow stretch): the departure test is the guard.
  const double max_sd = options_.max_residual_s * (locked_ ? 1.5 : 1.0);
  locked_ = span_s >= options_.min_span_s && sd <= max_sd && std::abs(rate_ - 1) <= options_.max_rate_error &&
            share >= options_.min_inlier_share * (locked_ ? 0.75 : 1.0);
  if (!locked_) departures_s_.clear();
}

void LinearWarpLock::check_departure(std::int64_t index, double mocap_time_s) {
  if (!locked_ || !std::isfinite(mocap_time_s)) return;
  departures_s_.push_back(mocap_time_s - at(index));
  const auto window = static_cast<std::size_t>(std::max(1.0, options_.unlock_window_s * options_.video_rate_hz));
  while (departures_s_.size() > window) departures_s_.pop_front();
  if (departures_s_.size() < window) return;
  if (std::abs(median_of(std::vector<double>(departures_s_.begin(), departures_s_.end()))) > options_.unlock_s) {
    ++breaks_;
    clear();
  }
}

void LinearWarpLock::clear() {
  evidence_.clear();
  departures_s_.clear();
  locked_ = false;
}

}  // namespace mvalign
