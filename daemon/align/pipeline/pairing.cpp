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
#include <cstdlib>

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

// Per row: the sum of clamped distances after the corrections, and how many joints.
void row_distances(const FramePairing& p, double clamp_px, std::vector<double>* sum, std::vector<int>* count) {
  sum->assign(p.pairs.size(), 0.0);
  count->assign(p.pairs.size(), 0);
  for (std::size_t r = 0; r < p.pairs.size(); ++r)
    for (std::size_t k = 0; k < static_cast<std::size_t>(kJointCount); ++k)
      if (p.pairs[r].usable[k]) {
        (*sum)[r] += std::min((p.pairs[r].detected_px[k] - p.corrections[r].apply(p.pairs[r].projected_px[k])).norm(), clamp_px);
        ++(*count)[r];
      }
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

// The line is moved by s0 video frames at the first video frame and s1 at the last (linear
// between). Each window of rows gets the curve of its fit cost over shifts on a grid, once; the
// summed curves score every (s0, s1) on the grid, and a parabola through the best and its
// neighbours places each sub-step. Windows where motion is too slow to tell have flat curves and
// weigh nothing: no threshold decides which count.
RobustLine refine_line(const AlignContext& c, const CameraCalibration& camera, const RobustLine& line) {
  constexpr int kSteps = 16;                       // grid points each side
  constexpr double kStepFrames = 1.0 / 8;          // [video frames]: +- 2 frames
  const double mocap_per_video = c.mocap.rate_hz / c.video_rate_hz;
  const int rows = c.rows(), window = std::max(10, static_cast<int>(std::lround(2 * c.video_rate_hz)));
  const double t_first = c.video_time_s(0), t_span = std::max(1e-9, c.video_time_s(rows - 1) - t_first);
  RobustLine out = line;
  for (int pass = 0; pass < 2; ++pass) {
    std::vector<std::vector<double>> curves;
    std::vector<double> where;  // window centre as a share of the span
    for (int start = 0; start < rows; start += window) {
      const int end = std::min(rows, start + window);
      std::vector<double> curve(2 * kSteps + 1, 0.0);
      int used = 0;
      for (int r = start; r < end; ++r) {
        const FrameDetections d = c.measured(r);
        const double f0 = out.at(c.video_time_s(r));
        if (f0 < 0 || f0 > c.mocap.frame_count - 1) continue;
        ++used;
        for (int i = 0; i <= 2 * kSteps; ++i) {
          const double f = std::clamp(f0 + (i - kSteps) * kStepFrames * mocap_per_video, 0.0, c.mocap.frame_count - 1.0);
          curve[static_cast<std::size_t>(i)] += frame_fit(d, project_at(c.mocap, camera, f), c.camera.clamp_px).cost_px;
        }
      }
      if (used == 0) continue;
      curves.push_back(std::move(curve));
      where.push_back((c.video_time_s((start + end - 1) / 2) - t_first) / t_span);
    }
    if (curves.empty()) return out;
    // Summed cost of the line shifted by (s0, s1) grid steps: each window read off its curve.
    const auto total = [&](double s0, double s1) {
      double sum = 0;
      for (std::size_t k = 0; k < curves.size(); ++k) {
        const double at = std::clamp(s0 + (s1 - s0) * where[k] + kSteps, 0.0, 2.0 * kSteps);
        const auto lo = static_cast<std::size_t>(std::min(at, 2.0 * kSteps - 1));
        const double u = at - static_cast<double>(lo);
        sum += (1 - u) * curves[k][lo] + u * curves[k][lo + 1];
      }
      return sum;
    };
    int b0 = 0, b1 = 0;
    double best = total(0, 0);
    for (int s0 = -kSteps; s0 <= kSteps; ++s0)
      for (int s1 = -kSteps; s1 <= kSteps; ++s1)
        if (const double v = total(s0, s1); v < best) best = v, b0 = s0, b1 = s1;
    const auto vertex = [&](double lo, double mid, double hi) { return lo + hi - 2 * mid > 0 ? 0.5 * (lo - hi) / (lo + hi - 2 * mid) : 0.0; };
    const double d0 = std::abs(b0) < kSteps ? vertex(total(b0 - 1, b1), best, total(b0 + 1, b1)) : 0.0;
    const double d1 = std::abs(b1) < kSteps ? vertex(total(b0, b1 - 1), best, total(b0, b1 + 1)) : 0.0;
    const double s0 = (b0 + d0) * kStepFrames * mocap_per_video, s1 = (b1 + d1) * kStepFrames * mocap_per_video;  // [mocap frames]
    // The shifted line through (t_first, line + s0) and (t_last, line + s1).
    out.b += (s1 - s0) / t_span;
    out.a += s0 - (s1 - s0) / t_span * t_first;
    if (std::abs(b0) < kSteps && std::abs(b1) < kSteps) break;  // inside the grid: done; at its edge, once more from there
  }
  return out;
}

}  // namespace mvalign
