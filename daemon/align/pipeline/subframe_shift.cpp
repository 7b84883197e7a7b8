#include "align/pipeline/subframe_shift.hpp"

#include <algorithm>
#include <vector>

namespace mvalign {

namespace {

// median_of (warp_tools) on the first n values of a small array: no allocation, as this runs for
// every row and shift of every window.
double median_first(std::array<double, kJointCount> v, std::size_t n) {
  const auto mid = v.begin() + static_cast<long>(n / 2);
  std::nth_element(v.begin(), mid, v.begin() + static_cast<long>(n));
  return *mid;
}

}  // namespace

std::optional<Eigen::Vector2d> median_offset(const std::array<Eigen::Vector2d, kJointCount>& detected_px,
                                             const std::array<Eigen::Vector2d, kJointCount>& projected_px,
                                             const std::array<bool, kJointCount>& usable) {
  std::array<double, kJointCount> dx{}, dy{};
  std::size_t n = 0;
  for (std::size_t k = 0; k < static_cast<std::size_t>(kJointCount); ++k)
    if (usable[k]) {
      dx[n] = detected_px[k].x() - projected_px[k].x();
      dy[n] = detected_px[k].y() - projected_px[k].y();
      ++n;
    }
  if (n < 3) return std::nullopt;
  return Eigen::Vector2d(median_first(dx, n), median_first(dy, n));
}

double offset_fit_cost(const std::array<Eigen::Vector2d, kJointCount>& detected_px,
                                       const std::array<Eigen::Vector2d, kJointCount>& projected_px,
                                       const std::array<bool, kJointCount>& usable, double clamp_px) {
  const std::optional<Eigen::Vector2d> offset = median_offset(detected_px, projected_px, usable);
  if (!offset) return 0.0;
  double sum = 0;
  for (std::size_t k = 0; k < static_cast<std::size_t>(kJointCount); ++k)
    if (usable[k]) sum += std::min((detected_px[k] - projected_px[k] - *offset).norm(), clamp_px);
  return sum;
}

std::vector<double> shift_grid(double max_shift, int steps) {
  std::vector<double> out;
  for (int s = -steps; s <= steps; ++s) out.push_back(max_shift * s / steps);
  return out;
}

double best_shift_of(const std::vector<double>& c, double max_shift) {
  const int steps = static_cast<int>(c.size() / 2);
  if (!(max_shift > 0) || steps < 1) return 0;
  const auto best = static_cast<int>(std::min_element(c.begin(), c.end()) - c.begin());
  if (c[static_cast<std::size_t>(best)] > 0.997 * c[static_cast<std::size_t>(steps)]) return 0;  // flat
  double at = best - steps;
  if (best > 0 && best < 2 * steps) {
    const double a = c[static_cast<std::size_t>(best - 1)], b = c[static_cast<std::size_t>(best)], d = c[static_cast<std::size_t>(best + 1)];
    if (a + d - 2 * b > 0) at += 0.5 * (a - d) / (a + d - 2 * b);
  }
  return max_shift * at / steps;
}

double best_shift(const std::function<double(double)>& cost, double max_shift, int steps) {
  if (!(max_shift > 0) || steps < 1) return 0;
  std::vector<double> c;
  for (double s : shift_grid(max_shift, steps)) c.push_back(cost(s));
  return best_shift_of(c, max_shift);
}

}  // namespace mvalign
