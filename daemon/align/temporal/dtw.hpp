// Dynamic time warping with a band: steps (1,0), (0,1), (1,1); cost the squared Euclidean
// distance between frames (no square root, as in Zhou's CTW toolbox). Ties between equal
// predecessors go to the diagonal, then to (i-1, j), then to (i, j-1).
//
// Memory is one byte per cell (for the path) of each 8-row stripe's span of the band, plus two
// rows of accumulated cost, so a band of a few seconds around a 5-minute warp fits in a few tens
// of MB. The inner loops are in dtw_kernels.hpp.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <utility>
#include <vector>

#include "core/status.hpp"

namespace mvalign {

using RowMatrixXd = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using WarpPath = std::vector<std::pair<int, int>>;  // (i into X, j into Y), from (0,0) to (n-1, m-1)

// Columns [lo[i], hi[i]] (inclusive) searched in row i.
struct DtwBand {
  std::vector<int> lo, hi;

  static DtwBand full(int n, int m);
  // `radius` columns either side of a monotone centre line (centre[i] in Y frames per X row).
  // anchored: the band is widened to reach (0, 0) and (n-1, m-1).
  static DtwBand around(const std::vector<double>& centre, int radius, int m, bool anchored = true);
  // Repairs a band so that a connected monotone path exists inside it (from (0,0) to
  // (n-1, m-1) when anchored).
  void make_feasible(int m, bool anchored = true);
  std::int64_t cells() const;
};

struct DtwResult {
  double distance = 0;    // accumulated squared Euclidean cost along the path
  WarpPath path;          // from (0, j0) to (n-1, j1); j0 = 0 and j1 = m-1 unless the ends are open
  std::int64_t cells = 0; // band cells evaluated
};

// X (n x d) and Y (m x d), one frame per row. `step_penalty` is added to the cost of every
// (1,0) and (0,1) step: a prior that the warp runs diagonally unless the data insist, which
// steadies it where motion is slow and the cost valley is flat (0: plain DTW).
// open_begin / open_end: the path may start anywhere in X's first row and end anywhere in its
// last (subsequence alignment: X is a part of Y), within the band.
struct DtwEnds {
  bool open_begin = false;
  bool open_end = false;
};
Result<DtwResult> dtw(const RowMatrixXd& X, const RowMatrixXd& Y, const DtwBand& band, double step_penalty = 0,
                      DtwEnds ends = {});
Result<DtwResult> dtw(const RowMatrixXd& X, const RowMatrixXd& Y);  // full band

// The warp as a function: mean Y frame matched to each X row.
std::vector<double> warp_centre(const WarpPath& path, int n);
// Mean absolute difference of two warps [Y frames].
double warp_difference(const WarpPath& a, const WarpPath& b, int n);

}  // namespace mvalign
