// Step 8 of the offline method: recorded together or apart. When the mocap and the video record
// one performance the true warp is a line, mocap time = offset + rate x video time with the rate
// 1 up to the clocks' drift; the CTW warp strays from it by a frame or two in slow stretches (its
// valley is flat there) and by seconds where the start is still or the mocap began late. A robust
// line through the CTW warp, moved sub-frame to where the joints fit best, is exact to a fraction
// of a frame everywhere. "auto" takes the line when the data say the recordings are one: most of
// the warp on it, its rate near 1, and its fit (after the per-frame offsets) as good as the warp's.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "align/pipeline/offline_stages.hpp"

namespace mvalign {
namespace {

std::string percent(double share) {
  char b[16];
  std::snprintf(b, sizeof b, "%.0f%%", 100 * share);
  return b;
}

std::string fixed(double v, int digits) {
  char b[32];
  std::snprintf(b, sizeof b, "%.*f", digits, v);
  return b;
}

// The worst stretch of at least `min_rows` rows off the line: how much worse the line fits there
// than the warp (ratio of mean distances), and where. A recording of one performance leaves the
// line only where any moment fits (the performer still): there the line fits as well.
struct Stretch {
  double ratio = 1;
  std::size_t first = 0, last = 0;
};
Stretch worst_off_line_stretch(const std::vector<char>& off, const FramePairing& line, const FramePairing& warp, double clamp_px, int min_rows) {
  std::vector<double> ls, ws;
  std::vector<int> ln, wn;
  row_distances(line, clamp_px, &ls, &ln);
  row_distances(warp, clamp_px, &ws, &wn);
  Stretch worst;
  for (std::size_t r = 0; r < off.size();) {
    if (!off[r]) { ++r; continue; }
    std::size_t e = r;
    while (e + 1 < off.size() && off[e + 1]) ++e;
    if (static_cast<int>(e - r + 1) >= min_rows) {
      double a = 0, b = 0;
      int na = 0, nb = 0;
      for (std::size_t k = r; k <= e; ++k) a += ls[k], na += ln[k], b += ws[k], nb += wn[k];
      const double ratio = na > 0 && nb > 0 && b > 0 ? (a / na) / (b / nb) : 1.0;
      if (ratio > worst.ratio) worst = {ratio, r, e};
    }
    r = e + 1;
  }
  return worst;
}

}  // namespace

std::string frame_ranges(const AlignContext& c, const std::vector<char>& off, int max_runs) {
  std::string out;
  int runs = 0;
  for (std::size_t r = 0; r < off.size();) {
    if (!off[r]) { ++r; continue; }
    std::size_t e = r;
    while (e + 1 < off.size() && off[e + 1]) ++e;
    if (runs++ < max_runs)
      out += (out.empty() ? "" : ", ") + std::to_string(c.keypoints().frame_index[r]) +
             (e > r ? "-" + std::to_string(c.keypoints().frame_index[e]) : "");
    r = e + 1;
  }
  if (runs > max_runs) out += " and " + std::to_string(runs - max_runs) + " more";
  return out;
}

Warp line_warp(const AlignContext& c, const RobustLine& line) {
  Warp w(static_cast<std::size_t>(c.rows()));
  for (int r = 0; r < c.rows(); ++r) w[static_cast<std::size_t>(r)] = line.at(c.video_time_s(r));
  return w;
}

PairingCheck check_pairing(const AlignContext& c, const CameraCalibration& camera, const Warp& warp) {
  const OfflineAlignOptions& o = *c.options;
  const double mocap_per_video = c.mocap.rate_hz / c.video_rate_hz;
  const double tolerance = o.together_tolerance_frames * mocap_per_video;  // [mocap frames]
  std::vector<double> x, y;
  for (int r = 0; r < c.rows(); ++r) {
    const double f = warp[static_cast<std::size_t>(r)];
    if (f <= 0 || f >= c.mocap.frame_count - 1) continue;  // held at an end of the mocap: no evidence
    x.push_back(c.video_time_s(r));
    y.push_back(f);
  }
  PairingCheck out;
  RobustLineOptions fit;
  fit.min_cut = tolerance;
  out.line = fit_robust_line(x, y, fit);
  out.rate = out.line.b / c.mocap.rate_hz;
  std::vector<char> off(static_cast<std::size_t>(c.rows()), 0);
  int on = 0, counted = 0;
  const Warp line = line_warp(c, out.line);
  for (int r = 0; r < c.rows(); ++r) {
    const auto k = static_cast<std::size_t>(r);
    if (line[k] < 0 || line[k] > c.mocap.frame_count - 1) continue;  // no mocap there: the warp cannot follow
    ++counted;
    const bool near = std::abs(warp[k] - line[k]) <= tolerance;
    on += near;
    off[k] = !near;
  }
  out.share = counted ? static_cast<double>(on) / counted : 0;
  out.off_line = frame_ranges(c, off);
  const FramePairing on_the_line = pair_frames(c, camera, line), on_the_warp = pair_frames(c, camera, warp);
  out.line_px = corrected_distance(on_the_line, c.camera.clamp_px);
  out.warp_px = corrected_distance(on_the_warp, c.camera.clamp_px);
  const Stretch stretch = worst_off_line_stretch(off, on_the_line, on_the_warp, c.camera.clamp_px,
                                                 std::max(2, static_cast<int>(std::lround(o.together_stretch_s * c.video_rate_hz))));
  const bool on_line = out.share >= o.together_min_share, rate_ok = std::abs(out.rate - 1) <= o.together_max_rate_error,
             fits = out.line_px <= o.together_max_cost_ratio * out.warp_px, nowhere_worse = stretch.ratio <= o.together_max_stretch_ratio;
  out.together = on_line && rate_ok && fits && nowhere_worse;
  out.reason = percent(out.share) + " of the time warp within " + fixed(o.together_tolerance_frames, 1) + " frames of a line of rate " +
               fixed(out.rate, 6) + " (together needs " + percent(o.together_min_share) + " and a rate within 1 +- " + fixed(o.together_max_rate_error, 3) +
               "); the line fits " + fixed(out.line_px, 2) + " px against the warp's " + fixed(out.warp_px, 2) + " px";
  if (!nowhere_worse)
    out.reason += "; where the warp leaves it (video frames " + std::to_string(c.keypoints().frame_index[stretch.first]) + "-" +
                  std::to_string(c.keypoints().frame_index[stretch.last]) + ") the line fits " + fixed(stretch.ratio, 2) + " x worse";
  return out;
}

namespace {

constexpr int kSteps = 16;               // grid points each side of the line
constexpr double kStepFrames = 1.0 / 8;  // grid step [video frames]: +- 2 frames

// Each window's fit cost (2 s of rows) over the grid of shifts of a line, once: the summed curves
// then score any line near it.
struct ShiftCurves {
  std::vector<std::vector<double>> cost;  // per window, 2 kSteps + 1 shifts
  std::vector<double> where;              // window centre as a share of the video's span
  long joints = 0;                        // joint costs summed into each shift's total
};

ShiftCurves shift_curves(const AlignContext& c, const CameraCalibration& camera, const RobustLine& line, double t_first, double t_span) {
  const double mocap_per_video = c.mocap.rate_hz / c.video_rate_hz;
  const int rows = c.rows(), window = std::max(10, static_cast<int>(std::lround(2 * c.video_rate_hz)));
  ShiftCurves out;
  for (int start = 0; start < rows; start += window) {
    const int end = std::min(rows, start + window);
    std::vector<double> curve(2 * kSteps + 1, 0.0);
    int used = 0;
    for (int r = start; r < end; ++r) {
      const FrameDetections d = c.measured(r);
      const double f0 = line.at(c.video_time_s(r));
      if (f0 < 0 || f0 > c.mocap.frame_count - 1) continue;
      ++used;
      out.joints += std::count(d.usable.begin(), d.usable.end(), true);
      for (int i = 0; i <= 2 * kSteps; ++i) {
        const double f = std::clamp(f0 + (i - kSteps) * kStepFrames * mocap_per_video, 0.0, c.mocap.frame_count - 1.0);
        curve[static_cast<std::size_t>(i)] += frame_fit(d, project_at(c.mocap, camera, f), c.camera.clamp_px).cost_px;
      }
    }
    if (used == 0) continue;
    out.cost.push_back(std::move(curve));
    out.where.push_back((c.video_time_s((start + end - 1) / 2) - t_first) / t_span);
  }
  return out;
}

// The summed cost of the line shifted by s0 grid steps at the first video frame and s1 at the
// last (linear between), each window read off its curve.
double total_cost(const ShiftCurves& curves, double s0, double s1) {
  double sum = 0;
  for (std::size_t k = 0; k < curves.cost.size(); ++k) {
    const double at = std::clamp(s0 + (s1 - s0) * curves.where[k] + kSteps, 0.0, 2.0 * kSteps);
    const auto lo = static_cast<std::size_t>(std::min(at, 2.0 * kSteps - 1));
    const double u = at - static_cast<double>(lo);
    sum += (1 - u) * curves.cost[k][lo] + u * curves.cost[k][lo + 1];
  }
  return sum;
}

struct GridBest {
  double s0 = 0, s1 = 0;  // [grid steps], sub-step
  double cost = 0;
  bool inside = true;     // not at the grid's edge
};

// The best (s0, s1) on the grid, a parabola through its neighbours placing each sub-step; with
// `level`, s0 = s1 only (the line's rate kept).
GridBest best_on_grid(const ShiftCurves& curves, bool level) {
  GridBest b;
  int b0 = 0, b1 = 0;
  b.cost = total_cost(curves, 0, 0);
  for (int s0 = -kSteps; s0 <= kSteps; ++s0)
    for (int s1 = level ? s0 : -kSteps; s1 <= (level ? s0 : kSteps); ++s1)
      if (const double v = total_cost(curves, s0, s1); v < b.cost) b.cost = v, b0 = s0, b1 = s1;
  const auto vertex = [](double lo, double mid, double hi) { return lo + hi - 2 * mid > 0 ? 0.5 * (lo - hi) / (lo + hi - 2 * mid) : 0.0; };
  b.inside = std::abs(b0) < kSteps && std::abs(b1) < kSteps;
  if (level) {
    const double d = b.inside ? vertex(total_cost(curves, b0 - 1, b0 - 1), b.cost, total_cost(curves, b0 + 1, b0 + 1)) : 0.0;
    b.s0 = b.s1 = b0 + d;
  } else {
    b.s0 = b0 + (std::abs(b0) < kSteps ? vertex(total_cost(curves, b0 - 1, b1), b.cost, total_cost(curves, b0 + 1, b1)) : 0.0);
    b.s1 = b1 + (std::abs(b1) < kSteps ? vertex(total_cost(curves, b0, b1 - 1), b.cost, total_cost(curves, b0, b1 + 1)) : 0.0);
  }
  return b;
}

}  // namespace

// Sub-frame: the line is moved to where the summed fit of every window is best. Its rate moves
// only where the data ask for it: the cost is a sum of clamped distances (a Laplace likelihood
// with scale b = the mean distance), so 2 (level - free) / b is a deviance of one degree of
// freedom, and a drift must beat together_drift_chi2 (windows where motion is too slow to tell
// have flat curves and weigh nothing). The CTW warp's own rate is often hundreds of ppm off on
// driftless clocks: the search starts from the level line (rate 1) through it, and from the
// CTW line too where the two part by more than a frame (a real drift, a wrong stated frame rate).
RobustLine refine_line(const AlignContext& c, const CameraCalibration& camera, const RobustLine& line) {
  const double mocap_per_video = c.mocap.rate_hz / c.video_rate_hz;
  const double t_first = c.video_time_s(0), t_span = std::max(1e-9, c.video_time_s(c.rows() - 1) - t_first);
  RobustLine level = line;
  level.b = c.mocap.rate_hz;
  level.a = line.at(t_first + t_span / 2) - level.b * (t_first + t_span / 2);
  std::vector<RobustLine> starts = {level};
  if (std::abs(line.b - level.b) * t_span / 2 > mocap_per_video) starts.push_back(line);
  RobustLine best = line;
  double best_cost = std::numeric_limits<double>::infinity();
  for (RobustLine out : starts) {
    double cost = best_cost;
    for (int pass = 0; pass < 3; ++pass) {
      const ShiftCurves curves = shift_curves(c, camera, out, t_first, t_span);
      if (curves.cost.empty() || curves.joints == 0) break;
      const GridBest same = best_on_grid(curves, true), free = best_on_grid(curves, false);
      const double scale_px = std::max(1e-6, free.cost / static_cast<double>(curves.joints));
      const GridBest& take = 2 * (same.cost - free.cost) / scale_px > c.options->together_drift_chi2 ? free : same;
      const double s0 = take.s0 * kStepFrames * mocap_per_video, s1 = take.s1 * kStepFrames * mocap_per_video;  // [mocap frames]
      out.b += (s1 - s0) / t_span;
      out.a += s0 - (s1 - s0) / t_span * t_first;
      cost = take.cost;
      if (take.inside) break;  // at the grid's edge: once more from there
    }
    if (cost < best_cost) best_cost = cost, best = out;
  }
  return best;
}

}  // namespace mvalign
