#include "align/temporal/dtw_kernels.hpp"

#include <immintrin.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cstddef>
#include <cstring>
#include <limits>
#include <vector>

namespace mvalign {
namespace detail {
namespace {

constexpr int S = kDtwStripe;
constexpr double kInf = std::numeric_limits<double>::infinity();
std::atomic<bool> force_portable{false};

// spread_bits[b]: byte r is bit r of b, for turning eight lane masks into eight direction bytes.
constexpr std::array<std::uint64_t, 256> make_spread_bits() {
  std::array<std::uint64_t, 256> t{};
  for (unsigned b = 0; b < 256; ++b)
    for (unsigned r = 0; r < 8; ++r)
      if (b & (1u << r)) t[b] |= std::uint64_t{1} << (8 * r);
  return t;
}
constexpr std::array<std::uint64_t, 256> kSpreadBits = make_spread_bits();

}  // namespace

bool dtw_avx2_available() {
  static const bool available = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  return available;
}

bool dtw_force_portable(bool force) { return force_portable.exchange(force); }

void dtw_stripe_costs_portable(const RowMatrixXd& X, int i0, int rows, const RowMatrixXd& Y, const double* y_sq_norm,
                               int c0, int width, double* out) {
  // Column-major kDtwStripe x width: column c - c0 holds the stripe's costs against Y(c).
  Eigen::Map<Eigen::Matrix<double, S, Eigen::Dynamic>> all(out, S, width);
  auto block = all.topRows(rows);
  block.noalias() = X.middleRows(i0, rows) * Y.middleRows(c0, width).transpose();
  const Eigen::VectorXd xx = X.middleRows(i0, rows).rowwise().squaredNorm();
  for (int q = 0; q < width; ++q) block.col(q) = ((xx.array() + y_sq_norm[c0 + q]) - 2 * block.col(q).array()).max(0.0);
}

// Four columns of Y at a time against all eight stripe rows: eight accumulators of four lanes,
// two loads of X and four broadcasts of Y per eight fused multiply-adds. Raw pointers only in
// here: Eigen's inline code must not be compiled for AVX2 and then shared with callers built
// for the baseline CPU.
__attribute__((target("avx2,fma"))) void dtw_stripe_costs_avx2(const RowMatrixXd& X, int i0, int rows,
                                                               const RowMatrixXd& Y, const double* y_sq_norm, int c0,
                                                               int width, double* out) {
  const int d = static_cast<int>(X.cols());
  // The stripe transposed (d x 8, zero rows past `rows`): one dimension of all eight frames is
  // two vectors.
  std::vector<double> xt_storage(static_cast<std::size_t>(d) * S);
  double* xt = xt_storage.data();
  alignas(32) double xx[S] = {};
  const double* x_base = X.data() + static_cast<std::ptrdiff_t>(i0) * d;
  for (int r = 0; r < S; ++r)
    for (int k = 0; k < d; ++k) {
      const double v = r < rows ? x_base[static_cast<std::ptrdiff_t>(r) * d + k] : 0.0;
      xt[k * S + r] = v;
      xx[r] += v * v;
    }
  const __m256d xx_lo = _mm256_load_pd(xx), xx_hi = _mm256_load_pd(xx + 4);
  const __m256d minus_two = _mm256_set1_pd(-2.0), zero = _mm256_setzero_pd();
  const double* y_base = Y.data();
  // Writes column q's eight costs from its two dot-product vectors.
#define MVALIGN_DTW_STORE(DOT_LO, DOT_HI, Q)                                                                      \
  do {                                                                                                            \
    const __m256d yy = _mm256_broadcast_sd(y_sq_norm + c0 + (Q));                                                 \
    double* o = out + static_cast<std::ptrdiff_t>(Q) * S;                                                         \
    _mm256_storeu_pd(o, _mm256_max_pd(zero, _mm256_fmadd_pd(minus_two, DOT_LO, _mm256_add_pd(xx_lo, yy))));       \
    _mm256_storeu_pd(o + 4, _mm256_max_pd(zero, _mm256_fmadd_pd(minus_two, DOT_HI, _mm256_add_pd(xx_hi, yy))));   \
  } while (0)
  int q = 0;
  for (; q + 4 <= width; q += 4) {
    const double* y0 = y_base + static_cast<std::ptrdiff_t>(c0 + q) * d;
    const double* y1 = y0 + d;
    const double* y2 = y1 + d;
    const double* y3 = y2 + d;
    __m256d a0l = zero, a0h = zero, a1l = zero, a1h = zero, a2l = zero, a2h = zero, a3l = zero, a3h = zero;
    for (int k = 0; k < d; ++k) {
      const __m256d xl = _mm256_loadu_pd(xt + k * S), xh = _mm256_loadu_pd(xt + k * S + 4);
      __m256d b = _mm256_broadcast_sd(y0 + k);
      a0l = _mm256_fmadd_pd(xl, b, a0l);
      a0h = _mm256_fmadd_pd(xh, b, a0h);
      b = _mm256_broadcast_sd(y1 + k);
      a1l = _mm256_fmadd_pd(xl, b, a1l);
      a1h = _mm256_fmadd_pd(xh, b, a1h);
      b = _mm256_broadcast_sd(y2 + k);
      a2l = _mm256_fmadd_pd(xl, b, a2l);
      a2h = _mm256_fmadd_pd(xh, b, a2h);
      b = _mm256_broadcast_sd(y3 + k);
      a3l = _mm256_fmadd_pd(xl, b, a3l);
      a3h = _mm256_fmadd_pd(xh, b, a3h);
    }
    MVALIGN_DTW_STORE(a0l, a0h, q);
    MVALIGN_DTW_STORE(a1l, a1h, q + 1);
    MVALIGN_DTW_STORE(a2l, a2h, q + 2);
    MVALIGN_DTW_STORE(a3l, a3h, q + 3);
  }
  for (; q < width; ++q) {
    const double* y0 = y_base + static_cast<std::ptrdiff_t>(c0 + q) * d;
    __m256d al = zero, ah = zero;
    for (int k = 0; k < d; ++k) {
      const __m256d b = _mm256_broadcast_sd(y0 + k);
      al = _mm256_fmadd_pd(_mm256_loadu_pd(xt + k * S), b, al);
      ah = _mm256_fmadd_pd(_mm256_loadu_pd(xt + k * S + 4), b, ah);
    }
    MVALIGN_DTW_STORE(al, ah, q);
  }
#undef MVALIGN_DTW_STORE
}

void dtw_stripe_recurrence_portable(const DtwStripe& s) {
  double v[S], w[S];  // v[r]: row r's value at its previous column; w[r]: the one before
  std::fill(v, v + S, kInf);
  std::fill(w, w + S, kInf);
  const int last_r = s.rows - 1;
  for (int t = s.c0; t <= s.c1 + S - 1; ++t) {
    const double* cost = s.cost + static_cast<std::ptrdiff_t>(t - s.c0 + kDtwCostPad) * S;
    std::uint8_t* dir = s.dir + static_cast<std::ptrdiff_t>(t - s.c0) * S;
    // Row r reads row r - 1's values of the two previous steps: go from the bottom row up so
    // they are still unchanged.
    for (int r = S - 1; r >= 0; --r) {
      const int c = t - r;
      const bool active = c >= s.lo[r] && c <= s.hi[r];
      const double diag = r == 0 ? s.above[c - 1] : w[r - 1];
      const double up = (r == 0 ? s.above[c] : v[r - 1]) + s.step_penalty;
      const double left = v[r] + s.step_penalty;
      const double from_above = up < diag ? up : diag;
      const std::uint8_t dir_above = up < diag ? kDtwUp : kDtwDiag;
      dir[r] = left < from_above ? kDtwLeft : dir_above;
      w[r] = v[r];
      v[r] = active ? std::min(left, from_above) + cost[r - r * S] : kInf;
    }
    const int c_last = t - last_r;
    if (c_last >= s.lo[last_r] && c_last <= s.hi[last_r]) s.last[c_last] = v[last_r];
  }
}

// Rows 0-3 in one vector, 4-7 in another. Shifting the values one row down (what row r reads
// of row r - 1) is a lane rotation and a blend; the cost of (r, t - r) is lane r of column
// t - r, gathered by blends of four loads.
__attribute__((target("avx2,fma"))) void dtw_stripe_recurrence_avx2(const DtwStripe& s) {
  const __m256d inf = _mm256_set1_pd(kInf), one = _mm256_set1_pd(1.0), pen = _mm256_set1_pd(s.step_penalty);
  alignas(32) double lo_d[S], hi_d[S];
  for (int r = 0; r < S; ++r) {
    lo_d[r] = s.lo[r];
    hi_d[r] = s.hi[r];
  }
  const __m256d lo_a = _mm256_load_pd(lo_d), lo_b = _mm256_load_pd(lo_d + 4);
  const __m256d hi_a = _mm256_load_pd(hi_d), hi_b = _mm256_load_pd(hi_d + 4);
  // col_a/col_b: the column each row works on at this step (t - r).
  __m256d col_a = _mm256_setr_pd(s.c0, s.c0 - 1, s.c0 - 2, s.c0 - 3);
  __m256d col_b = _mm256_setr_pd(s.c0 - 4, s.c0 - 5, s.c0 - 6, s.c0 - 7);
  __m256d v_a = inf, v_b = inf;                                      // D at each row's previous column
  __m256d up_a = _mm256_setr_pd(s.above[s.c0 - 1], kInf, kInf, kInf), up_b = inf;  // last step's "up": this step's diagonal
  const int last_r = s.rows - 1;
  alignas(32) double lanes[S];
  for (int t = s.c0; t <= s.c1 + S - 1; ++t) {
    const double* cb = s.cost + static_cast<std::ptrdiff_t>(t - s.c0 + kDtwCostPad) * S;
    __m256d cost_a = _mm256_loadu_pd(cb);
    cost_a = _mm256_blend_pd(cost_a, _mm256_loadu_pd(cb - 1 * S), 0b0010);
    cost_a = _mm256_blend_pd(cost_a, _mm256_loadu_pd(cb - 2 * S), 0b0100);
    cost_a = _mm256_blend_pd(cost_a, _mm256_loadu_pd(cb - 3 * S), 0b1000);
    __m256d cost_b = _mm256_loadu_pd(cb - 4 * S + 4);
    cost_b = _mm256_blend_pd(cost_b, _mm256_loadu_pd(cb - 5 * S + 4), 0b0010);
    cost_b = _mm256_blend_pd(cost_b, _mm256_loadu_pd(cb - 6 * S + 4), 0b0100);
    cost_b = _mm256_blend_pd(cost_b, _mm256_loadu_pd(cb - 7 * S + 4), 0b1000);
    const __m256d diag_a = up_a, diag_b = up_b;
    const __m256d rot_a = _mm256_permute4x64_pd(v_a, 0x93), rot_b = _mm256_permute4x64_pd(v_b, 0x93);  // [v3 v0 v1 v2]
    up_a = _mm256_blend_pd(rot_a, _mm256_broadcast_sd(s.above + t), 0b0001);
    up_b = _mm256_blend_pd(rot_b, rot_a, 0b0001);
    const __m256d up_pen_a = _mm256_add_pd(up_a, pen), up_pen_b = _mm256_add_pd(up_b, pen);
    const __m256d left_a = _mm256_add_pd(v_a, pen), left_b = _mm256_add_pd(v_b, pen);
    const __m256d from_up_a = _mm256_cmp_pd(up_pen_a, diag_a, _CMP_LT_OQ), from_up_b = _mm256_cmp_pd(up_pen_b, diag_b, _CMP_LT_OQ);
    const __m256d above_a = _mm256_min_pd(up_pen_a, diag_a), above_b = _mm256_min_pd(up_pen_b, diag_b);  // a < b ? a : b
    const __m256d from_left_a = _mm256_cmp_pd(left_a, above_a, _CMP_LT_OQ), from_left_b = _mm256_cmp_pd(left_b, above_b, _CMP_LT_OQ);
    const __m256d best_a = _mm256_min_pd(left_a, above_a), best_b = _mm256_min_pd(left_b, above_b);
    const __m256d active_a = _mm256_and_pd(_mm256_cmp_pd(col_a, lo_a, _CMP_GE_OQ), _mm256_cmp_pd(col_a, hi_a, _CMP_LE_OQ));
    const __m256d active_b = _mm256_and_pd(_mm256_cmp_pd(col_b, lo_b, _CMP_GE_OQ), _mm256_cmp_pd(col_b, hi_b, _CMP_LE_OQ));
    v_a = _mm256_blendv_pd(inf, _mm256_add_pd(best_a, cost_a), active_a);
    v_b = _mm256_blendv_pd(inf, _mm256_add_pd(best_b, cost_b), active_b);
    col_a = _mm256_add_pd(col_a, one);
    col_b = _mm256_add_pd(col_b, one);
    const unsigned left_bits = static_cast<unsigned>(_mm256_movemask_pd(from_left_a) | (_mm256_movemask_pd(from_left_b) << 4));
    const unsigned up_bits = static_cast<unsigned>(_mm256_movemask_pd(from_up_a) | (_mm256_movemask_pd(from_up_b) << 4));
    const std::uint64_t codes = (kSpreadBits[left_bits] << 1) | kSpreadBits[up_bits & ~left_bits];
    std::memcpy(s.dir + static_cast<std::ptrdiff_t>(t - s.c0) * S, &codes, sizeof codes);
    const int c_last = t - last_r;
    if (c_last >= s.lo[last_r] && c_last <= s.hi[last_r]) {
      _mm256_store_pd(lanes, v_a);
      _mm256_store_pd(lanes + 4, v_b);
      s.last[c_last] = lanes[last_r];
    }
  }
}

}  // namespace detail

void dtw_stripe_costs(const RowMatrixXd& X, int i0, int rows, const RowMatrixXd& Y, const double* y_sq_norm, int c0,
                      int width, double* out) {
  if (detail::dtw_avx2_available() && !detail::force_portable.load(std::memory_order_relaxed))
    detail::dtw_stripe_costs_avx2(X, i0, rows, Y, y_sq_norm, c0, width, out);
  else
    detail::dtw_stripe_costs_portable(X, i0, rows, Y, y_sq_norm, c0, width, out);
}

void dtw_stripe_recurrence(const DtwStripe& s) {
  if (detail::dtw_avx2_available() && !detail::force_portable.load(std::memory_order_relaxed))
    detail::dtw_stripe_recurrence_avx2(s);
  else
    detail::dtw_stripe_recurrence_portable(s);
}

const char* dtw_kernel_name() {
  return detail::dtw_avx2_available() && !detail::force_portable.load() ? "avx2+fma" : "portable";
}

}  // namespace mvalign
