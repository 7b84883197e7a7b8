#include "align/temporal/global_offset.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <numeric>
#include <unsupported/Eigen/FFT>

namespace mvalign {
namespace {

// Linear interpolation over runs of invalid samples no longer than max_gap; the rest stay invalid.
void fill_gaps(SampledSignal* s, int max_gap) {
  const int n = s->size();
  int last = -1;
  for (int i = 0; i < n; ++i) {
    if (!s->valid[static_cast<std::size_t>(i)]) continue;
    if (last >= 0 && i - last > 1 && i - last - 1 <= max_gap) {
      for (int k = last + 1; k < i; ++k) {
        const double a = static_cast<double>(k - last) / (i - last);
        s->value[static_cast<std::size_t>(k)] = (1 - a) * s->value[static_cast<std::size_t>(last)] + a * s->value[static_cast<std::size_t>(i)];
        s->valid[static_cast<std::size_t>(k)] = 1;
      }
    }
    last = i;
  }
}

// The signal at `rate_hz` from `start_s` for `count` samples, by linear interpolation.
SampledSignal resample(const SampledSignal& s, double rate_hz, double start_s, int count) {
  SampledSignal out;
  out.rate_hz = rate_hz;
  out.start_s = start_s;
  out.value.assign(static_cast<std::size_t>(count), 0);
  out.valid.assign(static_cast<std::size_t>(count), 0);
  for (int i = 0; i < count; ++i) {
    const double pos = (start_s + i / rate_hz - s.start_s) * s.rate_hz;
    const int k = static_cast<int>(std::floor(pos));
    if (k < 0 || k + 1 >= s.size()) continue;
    const auto a = static_cast<std::size_t>(k), b = a + 1;
    if (!s.valid[a] || !s.valid[b]) continue;
    const double f = pos - k;
    out.value[static_cast<std::size_t>(i)] = (1 - f) * s.value[a] + f * s.value[b];
    out.valid[static_cast<std::size_t>(i)] = 1;
  }
  return out;
}

// Normalised derivative of the smoothed signal: zero mean, unit variance over valid samples,
// exactly 0 where invalid (so that invalid samples add nothing to a correlation).
std::vector<double> normalised_derivative(const SampledSignal& s, int window) {
  const int n = s.size();
  std::vector<double> smooth(static_cast<std::size_t>(n), 0);
  std::vector<std::uint8_t> ok(static_cast<std::size_t>(n), 0);
  const int h = std::max(window / 2, 0);
  // Moving average over a window that must be fully valid.
  std::vector<double> csum(static_cast<std::size_t>(n) + 1, 0);
  std::vector<int> cbad(static_cast<std::size_t>(n) + 1, 0);
  for (int i = 0; i < n; ++i) {
    csum[static_cast<std::size_t>(i) + 1] = csum[static_cast<std::size_t>(i)] + (s.valid[static_cast<std::size_t>(i)] ? s.value[static_cast<std::size_t>(i)] : 0);
    cbad[static_cast<std::size_t>(i) + 1] = cbad[static_cast<std::size_t>(i)] + !s.valid[static_cast<std::size_t>(i)];
  }
  for (int i = h; i + h < n; ++i) {
    const auto lo = static_cast<std::size_t>(i - h), hi = static_cast<std::size_t>(i + h + 1);
    if (cbad[hi] - cbad[lo] > 0) continue;
    smooth[static_cast<std::size_t>(i)] = (csum[hi] - csum[lo]) / static_cast<double>(hi - lo);
    ok[static_cast<std::size_t>(i)] = 1;
  }
  std::vector<double> d(static_cast<std::size_t>(n), 0);
  std::vector<std::uint8_t> dok(static_cast<std::size_t>(n), 0);
  double sum = 0, sum2 = 0;
  int cnt = 0;
  for (int i = 1; i + 1 < n; ++i) {
    const auto a = static_cast<std::size_t>(i - 1), b = static_cast<std::size_t>(i + 1);
    if (!ok[a] || !ok[b]) continue;
    d[static_cast<std::size_t>(i)] = 0.5 * (smooth[b] - smooth[a]);
    dok[static_cast<std::size_t>(i)] = 1;
    sum += d[static_cast<std::size_t>(i)];
    sum2 += d[static_cast<std::size_t>(i)] * d[static_cast<std::size_t>(i)];
    ++cnt;
  }
  if (cnt < 2) return std::vector<double>(static_cast<std::size_t>(n), 0);
  const double mean = sum / cnt, sd = std::sqrt(std::max(sum2 / cnt - mean * mean, 1e-300));
  for (int i = 0; i < n; ++i) d[static_cast<std::size_t>(i)] = dok[static_cast<std::size_t>(i)] ? (d[static_cast<std::size_t>(i)] - mean) / sd : 0;
  return d;
}

// c[k] = sum_t a[t] b[t + k] for lags k in [-(na-1), nb-1], by FFT, at index k + na - 1.
std::vector<double> correlate(const std::vector<double>& a, const std::vector<double>& b) {
  std::size_t n = 1;
  while (n < a.size() + b.size()) n <<= 1;
  Eigen::FFT<double> fft;
  std::vector<double> ra(n, 0.0), pb(n, 0.0);
  for (std::size_t i = 0; i < a.size(); ++i) ra[a.size() - 1 - i] = a[i];  // reversed a
  std::copy(b.begin(), b.end(), pb.begin());
  std::vector<std::complex<double>> A, B;
  fft.fwd(A, ra);
  fft.fwd(B, pb);
  for (std::size_t i = 0; i < A.size(); ++i) A[i] *= B[i];
  std::vector<double> out;
  fft.inv(out, A);
  out.resize(a.size() + b.size() - 1);
  return out;
}

// Pearson correlation of a and b over the samples where both masks are set, per lag:
// sum(a b) / sqrt(sum(a^2) sum(b^2)) with each sum taken over that lag's overlap.
std::vector<double> normalised_correlation(const std::vector<double>& a, const std::vector<double>& b,
                                           const std::vector<double>& a_mask, const std::vector<double>& b_mask) {
  std::vector<double> a2(a.size()), b2(b.size());
  for (std::size_t i = 0; i < a.size(); ++i) a2[i] = a[i] * a[i];
  for (std::size_t i = 0; i < b.size(); ++i) b2[i] = b[i] * b[i];
  std::vector<double> ab = correlate(a, b);
  const std::vector<double> aa = correlate(a2, b_mask), bb = correlate(a_mask, b2);
  for (std::size_t i = 0; i < ab.size(); ++i) {
    const double den = std::sqrt(std::max(aa[i], 0.0) * std::max(bb[i], 0.0));
    ab[i] = den > 1e-9 ? ab[i] / den : 0;
  }
  return ab;
}

struct Peak { double lag = 0; double value = 0; double ratio = 0; };

// Best peak (sub-sample by a parabola) among lags with enough overlap, and its ratio to the best
// value at least `exclusion` samples away.
Peak find_peak(const std::vector<double>& c, const std::vector<double>& overlap_ok, int nv, int exclusion, int lag_lo, int lag_hi) {
  Peak p;
  int best = 0;
  bool found = false;  // lags are signed: no sentinel value
  for (int k = lag_lo; k <= lag_hi; ++k) {
    const auto i = static_cast<std::size_t>(k + nv - 1);
    if (k + nv - 1 < 0 || i >= c.size() || overlap_ok[i] == 0) continue;
    if (!found || c[i] > c[static_cast<std::size_t>(best + nv - 1)]) best = k;
    found = true;
  }
  if (!found) return p;
  const auto ib = static_cast<std::size_t>(best + nv - 1);
  p.value = c[ib];
  p.lag = best;
  if (ib > 0 && ib + 1 < c.size() && overlap_ok[ib - 1] && overlap_ok[ib + 1]) {
    const double a = c[ib - 1], b = c[ib], d = c[ib + 1];
    const double denom = a - 2 * b + d;
    if (denom < 0) p.lag += std::clamp(0.5 * (a - d) / denom, -0.5, 0.5);
  }
  double second = 0;
  for (int k = lag_lo; k <= lag_hi; ++k) {
    const auto i = static_cast<std::size_t>(k + nv - 1);
    if (k + nv - 1 < 0 || i >= c.size() || overlap_ok[i] == 0 || std::abs(k - best) < exclusion) continue;
    second = std::max(second, c[i]);
  }
  p.ratio = second > 1e-12 ? p.value / second : (p.value > 0 ? 1e6 : 0);
  return p;
}

}  // namespace

SampledSignal mocap_head_height(const MocapSequence& m) {
  SampledSignal s;
  s.rate_hz = m.rate_hz;
  s.start_s = m.start_time_s;
  s.value.assign(static_cast<std::size_t>(m.frame_count), 0);
  s.valid.assign(static_cast<std::size_t>(m.frame_count), 0);
  std::vector<double> ankles;
  for (int f = 0; f < m.frame_count; ++f)
    for (Joint a : {Joint::kLAnkle, Joint::kRAnkle})
      if (m.has(f, a)) ankles.push_back(m.pos(f, a).z());
  double floor = 0;
  if (!ankles.empty()) {
    const auto k = static_cast<long>(ankles.size() / 50);
    std::nth_element(ankles.begin(), ankles.begin() + k, ankles.end());
    floor = ankles[static_cast<std::size_t>(k)];
  }
  for (int f = 0; f < m.frame_count; ++f)
    if (m.has(f, Joint::kNeck)) {
      s.value[static_cast<std::size_t>(f)] = m.pos(f, Joint::kNeck).z() - floor;
      s.valid[static_cast<std::size_t>(f)] = 1;
    }
  return s;
}

SampledSignal video_head_height(const KeypointSequence& k, double rate_hz) {
  SampledSignal s;
  s.rate_hz = rate_hz;
  if (k.frame_count() == 0) return s;
  const std::int64_t first = k.frame_index.front();
  s.start_s = static_cast<double>(first) / rate_hz;
  const auto n = static_cast<std::size_t>(k.frame_index.back() - first + 1);
  s.value.assign(n, 0);
  s.valid.assign(n, 0);
  // Torso length (neck to mid-hip) [px] per frame: it does not change when the performer sinks,
  // only when they come nearer or go further, so dividing by its running median removes the
  // change of scale with distance that would otherwise swamp a few cm of sinking.
  std::vector<double> torso(n, std::nan(""));
  auto px = [&](int r, Joint j) {
    const Keypoint2& p = k.keypoints[KeypointSequence::at(r, j)];
    return Eigen::Vector2d(p.x_px, p.y_px);
  };
  for (int r = 0; r < k.frame_count(); ++r) {
    if (!k.has(r, Joint::kNeck) || !k.has(r, Joint::kLHip) || !k.has(r, Joint::kRHip)) continue;
    torso[static_cast<std::size_t>(k.frame_index[static_cast<std::size_t>(r)] - first)] =
        (px(r, Joint::kNeck) - 0.5 * (px(r, Joint::kLHip) + px(r, Joint::kRHip))).norm();
  }
  const int half = std::max(1, static_cast<int>(1.5 * rate_hz));
  std::vector<double> scale(n, std::nan(""));
  std::vector<double> window;
  for (std::size_t i = 0; i < n; i += 1) {
    window.clear();
    const std::size_t lo = i >= static_cast<std::size_t>(half) ? i - static_cast<std::size_t>(half) : 0;
    const std::size_t hi = std::min(n, i + static_cast<std::size_t>(half) + 1);
    for (std::size_t q = lo; q < hi; q += 3)
      if (std::isfinite(torso[q])) window.push_back(torso[q]);
    if (window.size() < 3) continue;
    std::nth_element(window.begin(), window.begin() + static_cast<long>(window.size() / 2), window.end());
    scale[i] = window[window.size() / 2];
  }
  for (int r = 0; r < k.frame_count(); ++r) {
    if (!k.has(r, Joint::kHead)) continue;
    const double head_y = k.keypoints[KeypointSequence::at(r, Joint::kHead)].y_px;
    double h = -1e300;
    for (Joint a : {Joint::kLAnkle, Joint::kRAnkle})
      if (k.has(r, a)) h = std::max(h, k.keypoints[KeypointSequence::at(r, a)].y_px - head_y);  // image y points down
    if (h <= -1e299) continue;
    const auto i = static_cast<std::size_t>(k.frame_index[static_cast<std::size_t>(r)] - first);
    s.value[i] = std::isfinite(scale[i]) && scale[i] > 1 ? h / scale[i] : h;
    s.valid[i] = 1;
  }
  return s;
}

namespace {

// Up to four further peaks, each the best lag outside the exclusion zones of those found, while
// above a fifth of the best.
std::vector<Peak> next_peaks(const std::vector<double>& c, const std::vector<double>& overlap_ok, int nv, int exclusion, int lo, int hi,
                             const Peak& peak) {
  std::vector<Peak> out;
  std::vector<double> masked = overlap_ok;
  double taken_lag = peak.lag;
  for (int n_alt = 0; n_alt < 4; ++n_alt) {
    for (int k = static_cast<int>(std::lround(taken_lag)) - exclusion; k <= static_cast<int>(std::lround(taken_lag)) + exclusion; ++k)
      if (k + nv - 1 >= 0 && static_cast<std::size_t>(k + nv - 1) < masked.size()) masked[static_cast<std::size_t>(k + nv - 1)] = 0;
    const Peak next = find_peak(c, masked, nv, exclusion, lo, hi);
    if (next.value <= 0.2 * peak.value) break;
    out.push_back(next);
    taken_lag = next.lag;
  }
  return out;
}

// Normalised derivatives of the two head heights (video, mocap) and their masks (1 where there
// is a value).
struct Derivatives {
  const std::vector<double>& dv;
  const std::vector<double>& dm;
  const std::vector<double>& mv;
  const std::vector<double>& mm;
};

// Local lags [s] of video windows (centres [s into the video]), searched near the global lag;
// windows with an ambiguous local peak are left out.
struct LocalLags {
  std::vector<double> centres_s, lags_s;
};
LocalLags local_lags(const Derivatives& d, const GlobalTemporalOptions& o, int window, int exclusion, double global_lag, double rate) {
  LocalLags out;
  const int nv = static_cast<int>(d.dv.size());
  const int wlen = nv / o.drift_windows;
  const int search = static_cast<int>(o.drift_search_s * rate);
  for (int w = 0; w < o.drift_windows && wlen > 4 * window; ++w) {
    std::vector<double> part(d.dv.size(), 0.0), pmask(d.dv.size(), 0.0);
    for (int t = w * wlen; t < (w + 1) * wlen; ++t) {
      part[static_cast<std::size_t>(t)] = d.dv[static_cast<std::size_t>(t)];
      pmask[static_cast<std::size_t>(t)] = d.mv[static_cast<std::size_t>(t)];
    }
    if (std::accumulate(pmask.begin(), pmask.end(), 0.0) < 0.5 * wlen) continue;
    const std::vector<double> cw = normalised_correlation(part, d.dm, pmask, d.mm);
    const std::vector<double> ow = correlate(pmask, d.mm);
    std::vector<double> ok(cw.size(), 0);
    const int centre = static_cast<int>(std::lround(global_lag));
    for (int k = centre - search; k <= centre + search; ++k) {
      const auto i = static_cast<std::size_t>(k + nv - 1);
      if (k + nv - 1 >= 0 && i < cw.size() && ow[i] > 0.5 * wlen) ok[i] = 1;
    }
    const Peak local = find_peak(cw, ok, nv, exclusion, centre - search, centre + search);
    if (local.value <= 0.3 || local.ratio < 1.2) continue;
    out.centres_s.push_back((w + 0.5) * wlen / rate);
    out.lags_s.push_back(local.lag / rate);
  }
  return out;
}

// A line through the local lags gives the rate correction (three windows at least).
void fit_drift(const LocalLags& local, double mocap_start_s, double video_start_s, LinearTimeMap* map) {
  const std::vector<double>& centres = local.centres_s;
  const std::vector<double>& lags = local.lags_s;
  if (centres.size() < 3) return;
  const double n = static_cast<double>(centres.size());
  const double mx = std::accumulate(centres.begin(), centres.end(), 0.0) / n;
  const double my = std::accumulate(lags.begin(), lags.end(), 0.0) / n;
  double sxy = 0, sxx = 0;
  for (std::size_t i = 0; i < centres.size(); ++i) {
    sxy += (centres[i] - mx) * (lags[i] - my);
    sxx += (centres[i] - mx) * (centres[i] - mx);
  }
  const double slope = sxx > 0 ? sxy / sxx : 0;
  // Local lag L(c) = my + slope (c - mx) at c seconds into the video; mocap time of video time
  // tv is tv + m.start - video.start + L(tv - video.start).
  map->scale = 1 + slope;
  map->offset_s = mocap_start_s - video_start_s + my - slope * (video_start_s + mx);
  map->drift_ppm = slope * 1e6;
}

}  // namespace

Status GlobalTemporalOptions::check() const {
  if (!(smoothing_s >= 0)) return invalid_argument("smoothing_s must be >= 0");
  if (!(min_overlap_fraction > 0 && min_overlap_fraction <= 1)) return invalid_argument("min_overlap_fraction must be in (0, 1]");
  if (!(max_gap_s >= 0)) return invalid_argument("max_gap_s must be >= 0");
  if (!(max_abs_offset_s >= 0)) return invalid_argument("max_abs_offset_s must be >= 0");
  if (drift_windows < 2) return invalid_argument("drift_windows must be >= 2");
  return Status::ok();
}

Result<LinearTimeMap> estimate_global_offset(const SampledSignal& mocap_in, const SampledSignal& video_in,
                                             const GlobalTemporalOptions& o) {
  MVALIGN_RETURN_IF_ERROR(o.check());
  if (!(mocap_in.rate_hz > 0) || !(video_in.rate_hz > 0)) return invalid_argument("both signals need a positive rate");
  SampledSignal mocap = mocap_in, video = video_in;
  fill_gaps(&mocap, static_cast<int>(o.max_gap_s * mocap.rate_hz));
  fill_gaps(&video, static_cast<int>(o.max_gap_s * video.rate_hz));
  // Work at the video rate, on the mocap clock's own time axis (scale from the rates: both are
  // in seconds, so the nominal scale is 1).
  const double rate = video.rate_hz;
  const int mocap_count = static_cast<int>(std::floor(mocap.size() / mocap.rate_hz * rate));
  const SampledSignal m = resample(mocap, rate, mocap.start_s, mocap_count);
  auto valid_count = [](const SampledSignal& s) { return static_cast<int>(std::count(s.valid.begin(), s.valid.end(), 1)); };
  const int min_samples = static_cast<int>(4 * rate);
  if (valid_count(m) < min_samples || valid_count(video) < min_samples)
    return Status(ErrorCode::kFailedPrecondition, "global temporal alignment needs at least 4 s of head height in both mocap (" +
                                                      std::to_string(valid_count(m) / rate) + " s) and video (" +
                                                      std::to_string(valid_count(video) / rate) + " s)");
  const int window = std::max(1, static_cast<int>(std::lround(o.smoothing_s * rate)));
  const std::vector<double> dv = normalised_derivative(video, window), dm = normalised_derivative(m, window);
  auto mask = [](const std::vector<double>& d) {
    std::vector<double> out(d.size());
    for (std::size_t i = 0; i < d.size(); ++i) out[i] = d[i] != 0 ? 1.0 : 0.0;
    return out;
  };
  const std::vector<double> mv = mask(dv), mm = mask(dm);
  // Normalised cross-correlation (Pearson over each lag's overlap), at lags whose overlap covers
  // enough of the shorter signal. Normalising per lag, not globally, keeps a short overlap with
  // a burst of motion from outscoring the true lag.
  std::vector<double> c = normalised_correlation(dv, dm, mv, mm);
  const std::vector<double> overlap = correlate(mv, mm);
  const double shorter = std::min(std::accumulate(mv.begin(), mv.end(), 0.0), std::accumulate(mm.begin(), mm.end(), 0.0));
  std::vector<double> overlap_ok(c.size(), 0);
  for (std::size_t i = 0; i < c.size(); ++i) overlap_ok[i] = overlap[i] >= o.min_overlap_fraction * shorter ? 1 : 0;
  const int nv = static_cast<int>(dv.size()), nm = static_cast<int>(dm.size());
  // Lag k (samples): video sample t matches mocap sample t + k, i.e. mocap time =
  // video time + (m.start + k / rate) - video.start.
  int lo = -(nv - 1), hi = nm - 1;
  if (o.max_abs_offset_s > 0) {
    const double base = video.start_s - m.start_s;  // lag of zero offset, in seconds
    lo = std::max(lo, static_cast<int>(std::floor((base - o.max_abs_offset_s) * rate)));
    hi = std::min(hi, static_cast<int>(std::ceil((base + o.max_abs_offset_s) * rate)));
  }
  const int exclusion = std::max(window * 2, static_cast<int>(std::lround(1.0 * rate)));
  const Peak peak = find_peak(c, overlap_ok, nv, exclusion, lo, hi);
  if (peak.value <= 0)
    return Status(ErrorCode::kFailedPrecondition, "no positive correlation between the mocap and video head heights: no overlap in time?");

  LinearTimeMap map;
  map.offset_s = m.start_s + peak.lag / rate - video.start_s;
  for (const Peak& next : next_peaks(c, overlap_ok, nv, exclusion, lo, hi, peak))
    map.alternatives.emplace_back(m.start_s + next.lag / rate - video.start_s, next.value);
  map.peak_correlation = peak.value;
  map.peak_ratio = peak.ratio;
  map.confidence = std::clamp(1.0 - 1.0 / std::max(peak.ratio, 1e-9), 0.0, 1.0);

  if (o.estimate_drift) {
    const LocalLags local = local_lags({dv, dm, mv, mm}, o, window, exclusion, peak.lag, rate);
    map.drift_windows_used = static_cast<int>(local.centres_s.size());
    fit_drift(local, m.start_s, video.start_s, &map);
  }
  return map;
}

}  // namespace mvalign
