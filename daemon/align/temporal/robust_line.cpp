#include "align/temporal/robust_line.hpp"

#include <algorithm>
#include <cmath>

namespace mvalign {
namespace {

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  const auto mid = v.begin() + static_cast<long>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

// Least squares over the points with keep[k] (the slope stays `b` when x does not vary).
void least_squares(const std::vector<double>& x, const std::vector<double>& y, const std::vector<char>& keep, RobustLine* l) {
  double n = 0, sx = 0, sy = 0;
  for (std::size_t k = 0; k < x.size(); ++k)
    if (keep[k]) n += 1, sx += x[k], sy += y[k];
  if (n < 1) return;
  const double mx = sx / n, my = sy / n;
  double sxx = 0, sxy = 0;
  for (std::size_t k = 0; k < x.size(); ++k)
    if (keep[k]) sxx += (x[k] - mx) * (x[k] - mx), sxy += (x[k] - mx) * (y[k] - my);
  if (sxx > 0) l->b = sxy / sxx;
  l->a = my - l->b * mx;
}

// Median slope of the pairs (k, k + n/2), then the median intercept.
void pair_median_start(const std::vector<double>& x, const std::vector<double>& y, RobustLine* l) {
  const std::size_t half = x.size() / 2;
  std::vector<double> slopes;
  slopes.reserve(half);
  for (std::size_t k = 0; k + half < x.size(); ++k)
    if (x[k + half] > x[k]) slopes.push_back((y[k + half] - y[k]) / (x[k + half] - x[k]));
  if (!slopes.empty()) l->b = median(std::move(slopes));
  std::vector<double> intercepts(x.size());
  for (std::size_t k = 0; k < x.size(); ++k) intercepts[k] = y[k] - l->b * x[k];
  l->a = median(std::move(intercepts));
}

}  // namespace

RobustLine fit_robust_line(const std::vector<double>& x, const std::vector<double>& y, const RobustLineOptions& o) {
  RobustLine l;
  l.count = static_cast<int>(x.size());
  if (x.empty()) return l;
  std::vector<char> keep(x.size(), 1);
  if (o.robust_start && x.size() >= 4) pair_median_start(x, y, &l);
  else least_squares(x, y, keep, &l);
  std::vector<double> r(x.size()), kept;
  for (int pass = 0; pass <= o.passes; ++pass) {
    if (pass > 0) least_squares(x, y, keep, &l);
    kept.clear();
    for (std::size_t k = 0; k < x.size(); ++k) {
      r[k] = y[k] - l.at(x[k]);
      if (keep[k]) kept.push_back(std::abs(r[k]));
    }
    l.sd = 1.4826 * median(kept);
    l.cut = std::max(o.sd_cut * l.sd, o.min_cut);
    for (std::size_t k = 0; k < x.size(); ++k) keep[k] = std::abs(r[k]) <= l.cut;
    if (std::find(keep.begin(), keep.end(), 1) == keep.end()) break;  // nothing within: keep the last fit
  }
  l.inlier_share = static_cast<double>(std::count(keep.begin(), keep.end(), 1)) / static_cast<double>(x.size());
  return l;
}

}  // namespace mvalign
