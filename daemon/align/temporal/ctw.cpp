#include "align/temporal/ctw.hpp"

#include <cmath>

namespace mvalign {

Status CtwOptions::check() const {
  MVALIGN_RETURN_IF_ERROR(cca.check());
  if (max_iterations < 1) return invalid_argument("CTW max_iterations must be >= 1");
  if (!(converged_change >= 0)) return invalid_argument("CTW converged_change must be >= 0");
  if (band_radius < 0) return invalid_argument("CTW band_radius must be >= 0");
  if (!(step_penalty >= 0)) return invalid_argument("CTW step_penalty must be >= 0");
  return Status::ok();
}

WarpPath linear_warp(int n, int m) {
  WarpPath p;
  int i = 0, j = 0;
  p.emplace_back(0, 0);
  // Walk the straight line, stepping diagonally when both indices lag it.
  while (i < n - 1 || j < m - 1) {
    const double ti = n > 1 ? static_cast<double>(i + 1) / (n - 1) : 2.0;
    const double tj = m > 1 ? static_cast<double>(j + 1) / (m - 1) : 2.0;
    if (std::abs(ti - tj) < 1e-12) { ++i; ++j; }
    else if (ti < tj) ++i;
    else ++j;
    p.emplace_back(std::min(i, n - 1), std::min(j, m - 1));
  }
  return p;
}

Result<CtwResult> ctw(const RowMatrixXd& X, const RowMatrixXd& Y, const CtwOptions& o, const WarpPath* initial) {
  MVALIGN_RETURN_IF_ERROR(o.check());
  const int n = static_cast<int>(X.rows()), m = static_cast<int>(Y.rows());
  if (n < 3 || m < 3) return invalid_argument("CTW needs at least 3 frames in each sequence");
  CtwResult out;
  out.path = initial ? *initial : linear_warp(n, m);
  for (int it = 0; it < o.max_iterations; ++it) {
    // Pair the frames along the current warp and fit the canonical directions.
    RowMatrixXd Xp(static_cast<Eigen::Index>(out.path.size()), X.cols()), Yp(static_cast<Eigen::Index>(out.path.size()), Y.cols());
    for (std::size_t k = 0; k < out.path.size(); ++k) {
      Xp.row(static_cast<Eigen::Index>(k)) = X.row(out.path[k].first);
      Yp.row(static_cast<Eigen::Index>(k)) = Y.row(out.path[k].second);
    }
    Result<CcaResult> c = cca(Xp, Yp, o.cca);
    if (!c) return c.status();
    const RowMatrixXd Xc = c->project_x(X), Yc = c->project_y(Y);
    const bool anchored = !o.ends.open_begin && !o.ends.open_end;
    const DtwBand band = o.band_radius > 0 ? DtwBand::around(warp_centre(out.path, n), o.band_radius, m, anchored) : DtwBand::full(n, m);
    double penalty = 0;
    if (o.step_penalty > 0) {
      double along = 0;
      for (const auto& [i, j] : out.path) along += (Xc.row(i) - Yc.row(j)).squaredNorm();
      penalty = o.step_penalty * along / static_cast<double>(out.path.size());
    }
    Result<DtwResult> d = dtw(Xc, Yc, band, penalty, o.ends);
    if (!d) return d.status();
    const double change = warp_difference(out.path, d->path, n);
    out.path = std::move(d->path);
    out.distance = d->distance;
    out.cca = std::move(*c);
    out.iterations = it + 1;
    out.warp_changes.push_back(change);
    if (change <= o.converged_change) {
      out.converged = true;
      break;
    }
  }
  return out;
}

}  // namespace mvalign
