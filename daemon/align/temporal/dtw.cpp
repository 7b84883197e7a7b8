#include "align/temporal/dtw.hpp"

#include "align/temporal/dtw_kernels.hpp"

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

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int S = kDtwStripe;

Status check_dtw_inputs(const RowMatrixXd& X, const RowMatrixXd& Y, const DtwBand& band, double step_penalty, DtwEnds ends) {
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
  return Status::ok();
}

// Directions, stripe by stripe in the kernels' skewed layout: stripe k starts at offset[k] and
// holds (span + S - 1) steps of S bytes.
std::vector<std::int64_t> direction_offsets(const DtwBand& band, int n) {
  const int stripes = (n + S - 1) / S;
  std::vector<std::int64_t> offset(static_cast<std::size_t>(stripes) + 1, 0);
  for (int k = 0; k < stripes; ++k) {
    const int first = k * S, last = std::min(n, first + S) - 1;
    const int span = band.hi[static_cast<std::size_t>(last)] - band.lo[static_cast<std::size_t>(first)] + 1;
    offset[static_cast<std::size_t>(k) + 1] = offset[static_cast<std::size_t>(k)] + static_cast<std::int64_t>(span + S - 1) * S;
  }
  return offset;
}

// The recurrence over every stripe: fills `dir` and returns the accumulated cost of row n - 1,
// indexed by column + 1.
std::vector<double> accumulate(const RowMatrixXd& X, const RowMatrixXd& Y, const DtwBand& band, double step_penalty, bool open_begin,
                               const std::vector<std::int64_t>& dir_offset, std::vector<std::uint8_t>* dir) {
  const int n = static_cast<int>(X.rows()), m = static_cast<int>(Y.rows());
  // D of the row above the current stripe, indexed by column + 1 (entry 0 is column -1; S more
  // at the end for the kernels' idle lanes). Before the first row it is a virtual row -1 from
  // which only the start cells are reached, diagonally and at no cost. The stripe's last row
  // goes to a second such row; the two swap after each stripe.
  const std::size_t row_size = static_cast<std::size_t>(m) + 1 + S;
  std::vector<double> above_row(row_size, kInf), last_row(row_size, kInf);
  if (open_begin) std::fill(above_row.begin(), above_row.begin() + m + 1, 0.0);
  else above_row[0] = 0.0;
  const Eigen::VectorXd yy = Y.rowwise().squaredNorm();
  std::vector<double> costs;
  int prev_lo = 0, prev_hi = -1;  // band of the row above the stripe
  for (int k = 0; k * S < n; ++k) {
    const int i0 = k * S;
    DtwStripe st;
    st.rows = std::min(S, n - i0);
    for (int r = 0; r < S; ++r) {
      const auto row = static_cast<std::size_t>(i0 + r);
      st.lo[r] = r < st.rows ? band.lo[row] : m + S;  // rows past the end never become active
      st.hi[r] = r < st.rows ? band.hi[row] : -S;
    }
    st.c0 = st.lo[0];
    st.c1 = st.hi[st.rows - 1];
    const int width = st.c1 - st.c0 + 1;
    costs.resize(static_cast<std::size_t>(width + 2 * kDtwCostPad) * S);
    dtw_stripe_costs(X, i0, st.rows, Y, yy.data(), st.c0, width, costs.data() + kDtwCostPad * S);
    double* const P = above_row.data() + 1;
    // Columns of the row above outside its band hold values of older rows: make them unreachable.
    if (k > 0) {
      for (int j = std::max(st.c0 - 1, -1); j < prev_lo; ++j) P[j] = kInf;
      for (int j = prev_hi + 1; j <= st.hi[0]; ++j) P[j] = kInf;
    }
    st.cost = costs.data();
    st.above = P;
    st.last = last_row.data() + 1;
    st.dir = dir->data() + dir_offset[static_cast<std::size_t>(k)];
    st.step_penalty = step_penalty;
    dtw_stripe_recurrence(st);
    prev_lo = st.lo[st.rows - 1];
    prev_hi = st.hi[st.rows - 1];
    std::swap(above_row, last_row);
  }
  return above_row;
}

// Back from (n - 1, end_j) along the directions to the start.
WarpPath trace_back(const DtwBand& band, int n, int m, int end_j, const std::vector<std::int64_t>& dir_offset, const std::vector<std::uint8_t>& dir) {
  WarpPath path;
  int i = n - 1, j = end_j;
  path.reserve(static_cast<std::size_t>(n + m));
  while (true) {
    path.emplace_back(i, j);
    const int stripe = i / S, r = i % S;
    const std::int64_t step = j + r - band.lo[static_cast<std::size_t>(stripe * S)];
    const std::uint8_t from = dir[static_cast<std::size_t>(dir_offset[static_cast<std::size_t>(stripe)] + step * S + r)];
    if (i == 0 && from == kDtwDiag) break;  // reached from the virtual row -1: the start
    if (from == kDtwDiag) { --i; --j; }
    else if (from == kDtwUp) { --i; }
    else { --j; }
  }
  std::reverse(path.begin(), path.end());
  return path;
}

}  // namespace

Result<DtwResult> dtw(const RowMatrixXd& X, const RowMatrixXd& Y, const DtwBand& band, double step_penalty, DtwEnds ends) {
  MVALIGN_RETURN_IF_ERROR(check_dtw_inputs(X, Y, band, step_penalty, ends));
  const int n = static_cast<int>(X.rows()), m = static_cast<int>(Y.rows());
  const std::vector<std::int64_t> dir_offset = direction_offsets(band, n);
  std::vector<std::uint8_t> dir(static_cast<std::size_t>(dir_offset.back()));
  const std::vector<double> last_row = accumulate(X, Y, band, step_penalty, ends.open_begin, dir_offset, &dir);
  const double* const last = last_row.data() + 1;  // row n - 1
  DtwResult out;
  int end_j = m - 1;
  if (ends.open_end) {
    const auto last_i = static_cast<std::size_t>(n - 1);
    for (int j = band.lo[last_i]; j <= band.hi[last_i]; ++j)
      if (last[j] < last[end_j] || end_j > band.hi[last_i]) end_j = j;
  }
  out.distance = last[end_j];  // includes the step penalties
  out.cells = band.cells();
  if (!std::isfinite(out.distance)) return Status(ErrorCode::kFailedPrecondition, "no warp path fits in the DTW band");
  out.path = trace_back(band, n, m, end_j, dir_offset, dir);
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
