// The two inner loops of DTW, a stripe of kDtwStripe rows at a time: the cost block (squared
// Euclidean distances between the stripe's frames of X and a run of frames of Y) and the
// recurrence over it.
//
// The stripe is walked in skewed order: at step t, row r works on column t - r. Each cell then
// depends only on cells of earlier steps, so the stripe's rows advance together as lanes of a
// vector instead of one chain of dependent min-and-add through a row. Each kernel has an
// AVX2+FMA version chosen at run time and a portable one; they give the same paths, and
// distances equal to rounding.
#pragma once

#include <Eigen/Core>
#include <cstdint>

namespace mvalign {

inline constexpr int kDtwStripe = 8;  // rows of X per stripe
inline constexpr int kDtwCostPad = kDtwStripe;  // cost columns either side of a stripe's span

using RowMatrixXd = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// out[(c - c0) * kDtwStripe + r] = |X(i0 + r) - Y(c)|^2 (clamped at 0) for r < rows and
// c in [c0, c0 + width); rows <= kDtwStripe. y_sq_norm[c] = |Y(c)|^2 for every row of Y.
// Entries of rows r >= rows are left unspecified.
void dtw_stripe_costs(const RowMatrixXd& X, int i0, int rows, const RowMatrixXd& Y, const double* y_sq_norm, int c0,
                      int width, double* out);

// One stripe of the recurrence D(i, j) = cost(i, j) + min(D(i-1, j-1), D(i-1, j) + penalty,
// D(i, j-1) + penalty), ties to the diagonal, then up, then left.
struct DtwStripe {
  int rows = 0;                 // <= kDtwStripe
  int lo[kDtwStripe], hi[kDtwStripe];  // band of each row, inclusive; rows >= `rows` never active
  int c0 = 0, c1 = 0;           // span: lo[0] .. hi[rows - 1]
  const double* cost = nullptr;  // cost[(c - c0 + kDtwCostPad) * kDtwStripe + r], as dtw_stripe_costs wrote it
  const double* above = nullptr;  // above[c]: D of the row before the stripe, c >= -1; infinite outside its band
  double* last = nullptr;       // last[c] = D(stripe row rows - 1, c) for c in its band
  std::uint8_t* dir = nullptr;  // dir[(t - c0) * kDtwStripe + r]: predecessor of (r, t - r), t in [c0, c1 + kDtwStripe - 1]
  double step_penalty = 0;
};
inline constexpr std::uint8_t kDtwDiag = 0, kDtwUp = 1, kDtwLeft = 2;  // predecessor (i-1,j-1), (i-1,j), (i,j-1)
void dtw_stripe_recurrence(const DtwStripe& s);

// Which kernels run on this CPU ("avx2+fma" or "portable"), for benchmarks.
const char* dtw_kernel_name();

namespace detail {
// The kernels behind the two calls above, for the test that they agree. The AVX2 ones must only
// be called where dtw_avx2_available() is true.
void dtw_stripe_costs_portable(const RowMatrixXd& X, int i0, int rows, const RowMatrixXd& Y, const double* y_sq_norm,
                               int c0, int width, double* out);
void dtw_stripe_costs_avx2(const RowMatrixXd& X, int i0, int rows, const RowMatrixXd& Y, const double* y_sq_norm,
                           int c0, int width, double* out);
void dtw_stripe_recurrence_portable(const DtwStripe& s);
void dtw_stripe_recurrence_avx2(const DtwStripe& s);
bool dtw_avx2_available();
// Forces the portable kernels (for tests); returns the previous setting.
bool dtw_force_portable(bool force);
}  // namespace detail

}  // namespace mvalign
