#include "align/spatial/frame_offset.hpp"

#include <algorithm>
#include <cmath>

namespace mvalign {
namespace {

double median(std::vector<double> v) {
  if (v.empty()) return std::nan("");
  const std::size_t mid = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(mid), v.end());
  return v[mid];
}

Eigen::Vector2d median_point(const std::vector<Eigen::Vector2d>& p) {
  std::vector<double> x, y;
  for (const auto& q : p) x.push_back(q.x()), y.push_back(q.y());
  return {median(x), median(y)};
}

}  // namespace

Status FrameOffsetOptions::check() const {
  if (scale_window_frames < 0) return invalid_argument("scale_window_frames must be >= 0");
  if (!(max_scale_change >= 0 && max_scale_change < 0.9)) return invalid_argument("max_scale_change must be in [0, 0.9)");
  if (min_joints < 1) return invalid_argument("min_joints must be >= 1");
  return Status::ok();
}

std::vector<FrameCorrection> fit_frame_corrections(const std::vector<FramePairs>& frames, const FrameOffsetOptions& o) {
  const std::size_t n = frames.size();
  std::vector<FrameCorrection> out(n);
  std::vector<double> log_scale(n, std::nan(""));
  std::vector<std::vector<Eigen::Vector2d>> proj(n), det(n);
  for (std::size_t r = 0; r < n; ++r) {
    for (int j = 0; j < kJointCount; ++j) {
      const auto k = static_cast<std::size_t>(j);
      if (!frames[r].usable[k] || !frames[r].projected_px[k].allFinite() || !frames[r].detected_px[k].allFinite()) continue;
      proj[r].push_back(frames[r].projected_px[k]);
      det[r].push_back(frames[r].detected_px[k]);
    }
    if (static_cast<int>(proj[r].size()) < o.min_joints) continue;
    out[r].centre_px = median_point(proj[r]);
    if (!o.fit_scale) continue;
    // Spread of each point set about its own median: their ratio is the scale.
    const Eigen::Vector2d dc = median_point(det[r]);
    std::vector<double> sp, sd;
    for (std::size_t i = 0; i < proj[r].size(); ++i) {
      sp.push_back((proj[r][i] - out[r].centre_px).norm());
      sd.push_back((det[r][i] - dc).norm());
    }
    const double a = median(sp), b = median(sd);
    if (a > 1 && b > 1) log_scale[r] = std::log(b / a);
  }
  // The camera already fits the overall scale, and detectors mark the body's outline a little
  // outside the joints: only changes relative to the session's median scale are corrected.
  std::vector<double> finite;
  for (double v : log_scale)
    if (std::isfinite(v)) finite.push_back(v);
  const double typical = finite.empty() ? 0 : median(finite);
  for (double& v : log_scale) v -= typical;
  const double bound = std::log1p(o.max_scale_change);
  for (std::size_t r = 0; r < n; ++r) {
    if (static_cast<int>(proj[r].size()) < o.min_joints) continue;
    if (o.fit_scale) {
      std::vector<double> window;
      const std::size_t w = static_cast<std::size_t>(o.scale_window_frames);
      for (std::size_t q = r > w ? r - w : 0; q <= std::min(n - 1, r + w); ++q)
        if (std::isfinite(log_scale[q])) window.push_back(log_scale[q]);
      if (!window.empty()) out[r].scale = std::exp(std::clamp(median(window), -bound, bound));
    }
    std::vector<double> dx, dy;
    for (std::size_t i = 0; i < proj[r].size(); ++i) {
      const Eigen::Vector2d d = det[r][i] - (out[r].centre_px + out[r].scale * (proj[r][i] - out[r].centre_px));
      dx.push_back(d.x());
      dy.push_back(d.y());
    }
    out[r].offset_px = {median(dx), median(dy)};
  }
  return out;
}

}  // namespace mvalign
