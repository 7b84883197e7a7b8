#include "align/pipeline/warp_tools.hpp"

#include <algorithm>
#include <cmath>

namespace mvalign {

bool mocap_joints_at(const MocapSequence& m, double frame, std::array<Eigen::Vector3d, kJointCount>* joints,
                     std::array<bool, kJointCount>* valid, int frame_limit) {
  const int count = frame_limit >= 0 ? std::min(m.frame_count, frame_limit) : m.frame_count;
  if (count <= 0) {
    valid->fill(false);
    return false;
  }
  const double f = std::clamp(frame, 0.0, static_cast<double>(count - 1));
  const int a = static_cast<int>(std::floor(f));
  const int b = std::min(a + 1, count - 1);
  const double t = f - a;
  bool all = true;
  for (int j = 0; j < kJointCount; ++j) {
    const Joint joint = joint_at(j);
    const auto k = static_cast<std::size_t>(j);
    (*valid)[k] = m.has(a, joint) && m.has(b, joint);
    all = all && (*valid)[k];
    if ((*valid)[k]) (*joints)[k] = (1 - t) * m.pos(a, joint) + t * m.pos(b, joint);
  }
  return all;
}

// Linear interpolation over runs of missing samples up to `max_gap` frames, per joint.
double mean_head_height_m(const MocapSequence& m) {
  double sum = 0;
  int n = 0;
  for (int f = 0; f < m.frame_count; ++f)
    if (m.has(f, Joint::kHead)) sum += m.pos(f, Joint::kHead).z(), ++n;
  return n > 0 ? sum / n : 0;
}

MocapSequence fill_mocap_gaps(const MocapSequence& in, int max_gap) {
  MocapSequence m = in;
  for (int j = 0; j < kJointCount; ++j) {
    const Joint joint = joint_at(j);
    int last = -1;
    for (int f = 0; f < m.frame_count; ++f) {
      if (!m.has(f, joint)) continue;
      if (last >= 0 && f - last > 1 && f - last - 1 <= max_gap)
        for (int k = last + 1; k < f; ++k) {
          const double a = static_cast<double>(k - last) / (f - last);
          m.joint_in_world_m[MocapSequence::at(k, joint)] = (1 - a) * m.pos(last, joint) + a * m.pos(f, joint);
          m.valid[MocapSequence::at(k, joint)] = 1;
        }
      last = f;
    }
  }
  return m;
}

Projected project_at(const MocapSequence& m, const CameraCalibration& cam, double frame, int frame_limit) {
  Projected p;
  std::array<Eigen::Vector3d, kJointCount> joints;
  std::array<bool, kJointCount> valid;
  mocap_joints_at(m, frame, &joints, &valid, frame_limit);
  for (int j = 0; j < kJointCount; ++j) {
    const auto k = static_cast<std::size_t>(j);
    p.ok[k] = valid[k] && project(cam, joints[k], &p.px[k]);
  }
  return p;
}

// A DTW-legal path through the cells nearest a warp given as a fractional Y index per X row.
WarpPath path_from_warp(const std::vector<double>& w, int m) {
  WarpPath p;
  int jp = 0;
  for (std::size_t i = 0; i < w.size(); ++i) {
    const int j = std::clamp(static_cast<int>(std::lround(w[i])), jp, m - 1);
    const int first = i == 0 ? 0 : (j > jp ? jp + 1 : jp);  // diagonal step if the warp advances
    for (int k = first; k <= j; ++k) p.emplace_back(static_cast<int>(i), k);
    jp = j;
  }
  for (int k = jp + 1; k < m; ++k) p.emplace_back(static_cast<int>(w.size()) - 1, k);
  return p;
}

namespace {
struct LineAt {
  double value = 0;        // of the fit at the row asked for
  double rms_residual = 0;
};
LineAt fit_line_at(const std::function<double(int)>& w, int lo, int hi, int at) {
  double sx = 0, sy = 0, sxx = 0, sxy = 0, syy = 0;
  const double n = hi - lo + 1, y0 = w(at);  // about (at, w(at)): small sums, no cancellation
  for (int k = lo; k <= hi; ++k) {
    const double x = k - at, y = w(k) - y0;
    sx += x; sy += y; sxx += x * x; sxy += x * y; syy += y * y;
  }
  const double den = n * sxx - sx * sx;
  const double slope = den > 0 ? (n * sxy - sx * sy) / den : 0;
  const double value = (sy - slope * sx) / n;
  // Sum of squared residuals of y = value + slope x, from the sums.
  const double ssr = syy - 2 * value * sy - 2 * slope * sxy + n * value * value + 2 * value * slope * sx + slope * slope * sxx;
  return {y0 + value, std::sqrt(std::max(0.0, ssr) / n)};
}
}  // namespace

double smoothed_warp_at(const std::function<double(int)>& w, int first, int last, int at, int half, double cliff_rows) {
  if (half <= 0 || last <= first) return w(at);
  const LineAt centred = fit_line_at(w, std::max(first, at - half), std::min(last, at + half), at);
  if (centred.rms_residual <= cliff_rows) return centred.value;
  const LineAt before = fit_line_at(w, std::max(first, at - half), at, at), after = fit_line_at(w, at, std::min(last, at + half), at);
  return before.rms_residual <= after.rms_residual ? before.value : after.value;
}

std::vector<double> smooth_warp(const std::vector<double>& w, int half, double cliff_rows) {
  const int n = static_cast<int>(w.size());
  if (half <= 0 || n < 3) return w;
  const auto at = [&](int r) { return w[static_cast<std::size_t>(r)]; };
  std::vector<double> out(w.size());
  for (int i = 0; i < n; ++i) out[static_cast<std::size_t>(i)] = smoothed_warp_at(at, 0, n - 1, i, half, cliff_rows);
  for (int i = 1; i < n; ++i) out[static_cast<std::size_t>(i)] = std::max(out[static_cast<std::size_t>(i)], out[static_cast<std::size_t>(i - 1)]);
  return out;
}

// Options for a short local chain from a known pose: cool start, small location steps.
McmcCameraOptions warm_start(const McmcCameraOptions& base, int chains) {
  McmcCameraOptions o = base;
  o.chains = chains;
  o.iterations = std::max(600, base.iterations / 3);
  o.start_temperature_px = 2 * base.temperature_px;
  o.location_sd_m = base.location_sd_m / 5;
  return o;
}

double median_of(std::vector<double> v) {
  if (v.empty()) return 0;
  const auto mid = v.begin() + static_cast<long>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

}  // namespace mvalign
