#include "align/temporal/dtw.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace mvalign {

DtwBand DtwBand::full(int n, int m) {
  DtwBand b;
  b.lo.assign(static_cast<std::size_t>(n), 0);
  b.hi.assign(static_cast<std::size_t>(n), m - 1);
  return b;
}

DtwBand DtwBand::around(const std::vector<double>& centre, int radius, int m, bool anchored) {
  DtwBand b;
  const std::size_t n = centre.size();
  b.lo.resize(n);
  b.hi.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    b.lo[i] = std::clamp(static_cast<int>(std::floor(centre[i])) - radius, 0, m - 1);
    b.hi[i] = std::clamp(static_cast<int>(std::ceil(centre[i])) + radius, 0, m - 1);
  }
  b.make_feasible(m, anchored);
  return b;
}

void DtwBand::make_feasible(int m, bool anchored) {
  const std::size_t n = lo.size();
  if (n == 0) return;
  if (anchored) {
    lo[0] = 0;
    hi[n - 1] = m - 1;
  }
  // lo must not decrease and hi must not decrease; each row must touch the previous one.
  for (std::size_t i = 1; i < n; ++i) lo[i] = std::max(lo[i], lo[i - 1]);
  for (std::size_t i = n - 1; i-- > 0;) hi[i] = std::min(hi[i], hi[i + 1]);
  for (std::size_t i = 0; i < n; ++i) {
    hi[i] = std::max(hi[i], lo[i]);
    if (i > 0 && lo[i] > hi[i - 1] + 1) lo[i] = hi[i - 1] + 1;
    if (i > 0) hi[i] = std::max(hi[i], hi[i - 1]);
  }
}

std::int64_t DtwBand::cells() const {
  std::int64_t c = 0;
  for (std::size_t i = 0; i < lo.size(); ++i) c += hi[i] - lo[i] + 1;
  return c;
}

Result<DtwResult> dtw(const RowMatrixXd& X, const RowMatrixXd& Y) {
  return dtw(X, Y, DtwBand::full(static_cast<int>(X.rows()), static_cast<int>(Y.rows())));
}

Result<DtwResult> dtw(const RowMatrixXd& X, const RowMatrixXd& Y, const DtwBand& band, double step_penalty, DtwEnds ends) {
  const int n = static_cast<int>(X.rows()), m = static_cast<int>(Y.rows());
  if (n == 0 || m == 0) return invalid_argument("DTW needs two non-empty sequences");
  if (X.cols() != Y.cols())
    return invalid_argument("DTW needs frames of one dimension: " + std::to_string(X.cols()) + " vs " + std::to_string(Y.cols()));
  if (static_cast<int>(band.lo.size()) != n || static_cast<int>(band.hi.size()) != n)
    return invalid_argument("DTW band has " + std::to_string(band.lo.size()) + " rows for " + std::to_string(n) + " frames");
  if (!(step_penalty >= 0)) return invalid_argument("DTW step penalty must be >= 0");
  if ((!ends.open_begin && band.lo[0] != 0) || (!ends.open_end && band.hi[static_cast<std::size_t>(n - 1)] != m - 1))
    return invalid_argument("DTW band must contain (0, 0) and (n-1, m-1) unless the ends are open");
  for (int i = 0; i < n; ++i) {
    const auto k = static_cast<std::size_t>(i);
    if (band.lo[k] < 0 || band.hi[k] >= m || band.lo[k] > band.hi[k] ||
        (i > 0 && (band.lo[k] < band.lo[k - 1] || band.lo[k] > band.hi[k - 1] + 1 || band.hi[k] < band.hi[k - 1])))
      return invalid_argument("DTW band is not monotone and connected at row " + std::to_string(i));
  }
  constexpr double kInf = std::numeric_limits<double>::infinity();
  constexpr std::uint8_t kDiag = 0, kUp = 1, kLeft = 2, kStart = 3;  // predecessor (i-1,j-1), (i-1,j), (i,j-1); none
  // Per-row offsets into the direction store.
  std::vector<std::int64_t> offset(static_cast<std::size_t>(n) + 1, 0);
  for (int i = 0; i < n; ++i)
    offset[static_cast<std::size_t>(i) + 1] = offset[static_cast<std::size_t>(i)] + band.hi[static_cast<std::size_t>(i)] - band.lo[static_cast<std::size_t>(i)] + 1;
  std::vector<std::uint8_t> dir(static_cast<std::size_t>(offset.back()));
  // Accumulated cost of the previous and current rows, indexed by column (full width keeps
  // indexing simple; only [lo, hi] of each row is written).
  std::vector<double> prev(static_cast<std::size_t>(m), kInf), cur(static_cast<std::size_t>(m), kInf);
  // Costs of a row as |x|^2 + |y|^2 - 2 x.y: one matrix-vector product over the band instead of
  // a scalar loop per cell.
  const Eigen::VectorXd yy = Y.rowwise().squaredNorm();
  Eigen::VectorXd row_cost(m);
  for (int i = 0; i < n; ++i) {
    const int lo = band.lo[static_cast<std::size_t>(i)], hi = band.hi[static_cast<std::size_t>(i)];
    const int width = hi - lo + 1;
    row_cost.head(width).noalias() = Y.middleRows(lo, width) * X.row(i).transpose();
    row_cost.head(width) = (yy.segment(lo, width).array() - 2 * row_cost.head(width).array() + X.row(i).squaredNorm()).max(0.0);
    std::uint8_t* row_dir = dir.data() + offset[static_cast<std::size_t>(i)];
    double* P = prev.data();
    double* C = cur.data();
    const double* cost = row_cost.data() - lo;  // cost[j] for j in [lo, hi]
    if (i == 0) {
      // First row: the start cell (or every cell, open-begin), else reached from the left.
      double left = kInf;
      for (int j = lo; j <= hi; ++j) {
        double best = left + step_penalty;
        std::uint8_t from = kLeft;
        if (j == 0 || ends.open_begin) { best = 0; from = kStart; }
        C[j] = best + cost[j];
        row_dir[j - lo] = from;
        left = C[j];
      }
    } else {
      const int plo = band.lo[static_cast<std::size_t>(i - 1)], phi = band.hi[static_cast<std::size_t>(i - 1)];
      // Columns of prev outside the previous row's band hold stale rows: make them unreachable
      // so that the inner loop needs no bounds tests.
      for (int j = std::max(lo - 1, 0); j < plo; ++j) P[j] = kInf;
      for (int j = phi + 1; j <= hi; ++j) P[j] = kInf;
      double left = kInf;
      for (int j = lo; j <= hi; ++j) {
        const double diag = j > 0 ? P[j - 1] : kInf;
        const double up = P[j] + step_penalty;
        const double lft = left + step_penalty;
        // Branch-free (which predecessor wins is unpredictable): diagonal, then up on a strict
        // win, then left on a strict win.
        const double above = up < diag ? up : diag;
        const std::uint8_t from_above = up < diag ? kUp : kDiag;
        const double best = lft < above ? lft : above;
        row_dir[j - lo] = lft < above ? kLeft : from_above;
        C[j] = best + cost[j];
        left = C[j];
      }
    }
    // prev now holds row i-1 only where written; the next row marks the rest unreachable.
    std::swap(prev, cur);
  }
  DtwResult out;
  int end_j = m - 1;
  if (ends.open_end) {
    const auto last = static_cast<std::size_t>(n - 1);
    for (int j = band.lo[last]; j <= band.hi[last]; ++j)
      if (prev[static_cast<std::size_t>(j)] < prev[static_cast<std::size_t>(end_j)] || end_j > band.hi[last]) end_j = j;
  }
  out.distance = prev[static_cast<std::size_t>(end_j)];  // includes the step penalties
  out.cells = offset.back();
  if (!std::isfinite(out.distance)) return Status(ErrorCode::kFailedPrecondition, "no warp path fits in the DTW band");
  int i = n - 1, j = end_j;
  out.path.reserve(static_cast<std::size_t>(n + m));
  while (true) {
    out.path.emplace_back(i, j);
    const std::uint8_t from = dir[static_cast<std::size_t>(offset[static_cast<std::size_t>(i)] + j - band.lo[static_cast<std::size_t>(i)])];
    if (from == kStart) break;
    if (from == kDiag) { --i; --j; }
    else if (from == kUp) { --i; }
    else { --j; }
  }
  std::reverse(out.path.begin(), out.path.end());
  return out;
}

std::vector<double> warp_centre(const WarpPath& path, int n) {
  std::vector<double> sum(static_cast<std::size_t>(n), 0), count(static_cast<std::size_t>(n), 0);
  for (const auto& [i, j] : path) {
    if (i < 0 || i >= n) continue;
    sum[static_cast<std::size_t>(i)] += j;
    count[static_cast<std::size_t>(i)] += 1;
  }
  for (int i = 0; i < n; ++i) {
    const auto k = static_cast<std::size_t>(i);
    sum[k] = count[k] > 0 ? sum[k] / count[k] : (i > 0 ? sum[k - 1] : 0);
  }
  return sum;
}

double warp_difference(const WarpPath& a, const WarpPath& b, int n) {
  const std::vector<double> wa = warp_centre(a, n), wb = warp_centre(b, n);
  double s = 0;
  for (int i = 0; i < n; ++i) s += std::abs(wa[static_cast<std::size_t>(i)] - wb[static_cast<std::size_t>(i)]);
  return n > 0 ? s / n : 0;
}

}  // namespace mvalign
