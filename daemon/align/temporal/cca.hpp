// Canonical correlation analysis as the regularised generalised eigenproblem
//   [0 Cxy; Cyx 0] v = rho [Cxx + r_x I, 0; 0, Cyy + r_y I] v
// (Zhou & De la Torre 2009): directions Vx, Vy that make X Vx and Y Vy maximally correlated.
// Regularisation mixes each covariance with a scaled identity, C <- (1 - l) C + l tr(C)/d I, and
// the number of directions keeps `energy` of the summed canonical correlations.
#pragma once

#include <Eigen/Core>

#include "align/temporal/dtw.hpp"
#include "core/status.hpp"

namespace mvalign {

struct CcaOptions {
  double regularisation = 0.1;   // l in [0, 1): 0 plain CCA; Zhou uses 0 - 0.6
  double energy = 0.95;          // keep directions up to this share of the summed correlations
  int max_dims = 0;              // 0: no limit beyond min(dx, dy)
  Status check() const;
};

struct CcaResult {
  Eigen::MatrixXd Vx, Vy;            // dx x k, dy x k
  Eigen::VectorXd correlations;      // k canonical correlations, descending
  Eigen::RowVectorXd mean_x, mean_y; // subtracted before projecting
  RowMatrixXd project_x(const RowMatrixXd& X) const;
  RowMatrixXd project_y(const RowMatrixXd& Y) const;
};

// Rows of X and Y are paired samples (n x dx, n x dy).
Result<CcaResult> cca(const RowMatrixXd& X, const RowMatrixXd& Y, const CcaOptions& options = {});

}  // namespace mvalign
