#include "align/temporal/cca.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <vector>

namespace mvalign {

Status CcaOptions::check() const {
  if (!(regularisation >= 0 && regularisation < 1)) return invalid_argument("CCA regularisation must be in [0, 1)");
  if (!(energy > 0 && energy <= 1)) return invalid_argument("CCA energy must be in (0, 1]");
  if (max_dims < 0) return invalid_argument("CCA max_dims must be >= 0");
  return Status::ok();
}

RowMatrixXd CcaResult::project_x(const RowMatrixXd& X) const { return (X.rowwise() - mean_x) * Vx; }
RowMatrixXd CcaResult::project_y(const RowMatrixXd& Y) const { return (Y.rowwise() - mean_y) * Vy; }

Result<CcaResult> cca(const RowMatrixXd& X, const RowMatrixXd& Y, const CcaOptions& o) {
  MVALIGN_RETURN_IF_ERROR(o.check());
  const Eigen::Index n = X.rows(), dx = X.cols(), dy = Y.cols();
  if (Y.rows() != n) return invalid_argument("CCA needs paired rows: " + std::to_string(n) + " vs " + std::to_string(Y.rows()));
  if (n < 3 || dx == 0 || dy == 0) return invalid_argument("CCA needs at least 3 paired samples of non-empty features");
  CcaResult r;
  r.mean_x = X.colwise().mean();
  r.mean_y = Y.colwise().mean();
  const RowMatrixXd Xc = X.rowwise() - r.mean_x, Yc = Y.rowwise() - r.mean_y;
  const double inv = 1.0 / static_cast<double>(n - 1);
  auto regularise = [&](Eigen::MatrixXd C) {
    const double d = static_cast<double>(C.rows());
    const double scale = std::max(C.trace() / d, 1e-12);
    C = (1 - o.regularisation) * C;
    C.diagonal().array() += o.regularisation * scale + 1e-9 * scale;  // keep B positive definite
    return C;
  };
  const Eigen::MatrixXd Cxx = regularise((Xc.transpose() * Xc) * inv);
  const Eigen::MatrixXd Cyy = regularise((Yc.transpose() * Yc) * inv);
  const Eigen::MatrixXd Cxy = (Xc.transpose() * Yc) * inv;
  const Eigen::Index d = dx + dy;
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(d, d), B = Eigen::MatrixXd::Zero(d, d);
  A.topRightCorner(dx, dy) = Cxy;
  A.bottomLeftCorner(dy, dx) = Cxy.transpose();
  B.topLeftCorner(dx, dx) = Cxx;
  B.bottomRightCorner(dy, dy) = Cyy;
  Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd> es(A, B);
  if (es.info() != Eigen::Success) return Status(ErrorCode::kFailedPrecondition, "CCA eigenproblem did not converge");
  // Eigenvalues come in +-rho pairs; the positive half, largest first, are the correlations.
  const Eigen::VectorXd& ev = es.eigenvalues();  // ascending
  std::vector<Eigen::Index> order;
  for (Eigen::Index i = d - 1; i >= 0 && ev[i] > 1e-12; --i) order.push_back(i);
  const Eigen::Index kmax = std::min<Eigen::Index>({static_cast<Eigen::Index>(order.size()), dx, dy,
                                                    o.max_dims > 0 ? o.max_dims : d});
  if (kmax == 0) return Status(ErrorCode::kFailedPrecondition, "CCA found no correlated directions");
  double total = 0;
  for (Eigen::Index i = 0; i < kmax; ++i) total += ev[order[static_cast<std::size_t>(i)]];
  Eigen::Index k = 0;
  for (double acc = 0; k < kmax && acc < o.energy * total - 1e-15; ++k) acc += ev[order[static_cast<std::size_t>(k)]];
  k = std::max<Eigen::Index>(k, 1);
  r.Vx.resize(dx, k);
  r.Vy.resize(dy, k);
  r.correlations.resize(k);
  for (Eigen::Index c = 0; c < k; ++c) {
    const Eigen::VectorXd v = es.eigenvectors().col(order[static_cast<std::size_t>(c)]);
    // B-orthonormal eigenvectors split into equal-variance halves: scale each to unit variance.
    Eigen::VectorXd vx = v.head(dx), vy = v.tail(dy);
    const double sx = std::sqrt(std::max(vx.dot(Cxx * vx), 1e-300)), sy = std::sqrt(std::max(vy.dot(Cyy * vy), 1e-300));
    r.Vx.col(c) = vx / sx;
    r.Vy.col(c) = vy / sy;
    r.correlations[c] = ev[order[static_cast<std::size_t>(c)]];
  }
  return r;
}

}  // namespace mvalign
