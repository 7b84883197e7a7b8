#include "align/online/linear_warp_lock.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include "align/pipeline/warp_tools.hpp"
#include "align/temporal/robust_line.hpp"

namespace mvalign {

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
  // Least squares, then again on the points within 3 robust sd (at least outlier_s) of it.
  RobustLineOptions fit;
  fit.passes = 2;
  fit.min_cut = options_.outlier_s;
  fit.robust_start = false;  // the evidence is the DTW's well-determined frames
  const RobustLine l = fit_robust_line(x, y, fit);
  const double sd = l.sd, share = l.inlier_share;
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
