#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <map>
#include <random>

#include "align/temporal/cca.hpp"
#include "align/temporal/ctw.hpp"
#include "align/temporal/dtw.hpp"
#include "align/temporal/dtw_kernels.hpp"

namespace mvalign {
namespace {

RowMatrixXd random_sequence(int n, int d, std::mt19937& rng) {
  std::normal_distribution<double> g(0, 1);
  RowMatrixXd X(n, d);
  for (int i = 0; i < n; ++i)
    for (int k = 0; k < d; ++k) X(i, k) = g(rng);
  return X;
}

void expect_legal(const WarpPath& p, int n, int m) {
  ASSERT_FALSE(p.empty());
  EXPECT_EQ(p.front(), std::make_pair(0, 0));
  EXPECT_EQ(p.back(), std::make_pair(n - 1, m - 1));
  for (std::size_t k = 1; k < p.size(); ++k) {
    const int di = p[k].first - p[k - 1].first, dj = p[k].second - p[k - 1].second;
    EXPECT_TRUE((di == 1 && dj == 0) || (di == 0 && dj == 1) || (di == 1 && dj == 1)) << k;
  }
}

// The textbook recursion, memoised: D(i, j) = c(i, j) + min(D(i-1, j-1), D(i-1, j), D(i, j-1)).
double reference_dtw(const RowMatrixXd& X, const RowMatrixXd& Y) {
  std::map<std::pair<int, int>, double> memo;
  std::function<double(int, int)> D = [&](int i, int j) -> double {
    if (i < 0 || j < 0) return std::numeric_limits<double>::infinity();
    const double c = (X.row(i) - Y.row(j)).squaredNorm();
    if (i == 0 && j == 0) return c;
    auto it = memo.find({i, j});
    if (it != memo.end()) return it->second;
    const double v = c + std::min({D(i - 1, j - 1), D(i - 1, j), D(i, j - 1)});
    memo[{i, j}] = v;
    return v;
  };
  return D(static_cast<int>(X.rows()) - 1, static_cast<int>(Y.rows()) - 1);
}

TEST(Dtw, MatchesTheTextbookRecursion) {
  std::mt19937 rng(1);
  for (int trial = 0; trial < 40; ++trial) {
    const int n = 3 + static_cast<int>(rng() % 14), m = 3 + static_cast<int>(rng() % 14);
    const RowMatrixXd X = random_sequence(n, 3, rng), Y = random_sequence(m, 3, rng);
    Result<DtwResult> r = dtw(X, Y);
    ASSERT_TRUE(r) << r.status().message();
    EXPECT_NEAR(r->distance, reference_dtw(X, Y), 1e-9);
    expect_legal(r->path, n, m);
    double along = 0;
    for (const auto& [i, j] : r->path) along += (X.row(i) - Y.row(j)).squaredNorm();
    EXPECT_NEAR(along, r->distance, 1e-9) << "the path carries the distance";
    EXPECT_EQ(r->cells, static_cast<std::int64_t>(n) * m);
  }
}

TEST(Dtw, TiesPreferDiagonalThenUpThenLeft) {
  const RowMatrixXd X = RowMatrixXd::Zero(3, 2), Y = RowMatrixXd::Zero(5, 2);
  Result<DtwResult> r = dtw(X, Y);
  ASSERT_TRUE(r);
  const WarpPath expected = {{0, 0}, {0, 1}, {0, 2}, {1, 3}, {2, 4}};
  EXPECT_EQ(r->path, expected);
  Result<DtwResult> tall = dtw(RowMatrixXd::Zero(4, 1), RowMatrixXd::Zero(2, 1));
  ASSERT_TRUE(tall);
  const WarpPath expected_tall = {{0, 0}, {1, 0}, {2, 0}, {3, 1}};
  EXPECT_EQ(tall->path, expected_tall);
}

TEST(Dtw, BandAroundTheTrueWarpGivesTheSameAnswerInFewerCells) {
  // Y is X stretched by a smooth warp: DTW recovers it; a band of +-6 frames around the
  // linear warp, wide enough, finds the same path.
  const int n = 300, m = 360;
  RowMatrixXd X(n, 2), Y(m, 2);
  for (int i = 0; i < n; ++i) X.row(i) << std::sin(0.05 * i), std::cos(0.031 * i);
  std::vector<double> true_j(static_cast<std::size_t>(n));
  for (int j = 0; j < m; ++j) {
    const double t = (m - 1.0) > 0 ? j / (m - 1.0) : 0;
    const double u = t + 0.02 * std::sin(2 * M_PI * t);  // warp of Y's time onto X's
    const double i = u * (n - 1);
    Y.row(j) << std::sin(0.05 * i), std::cos(0.031 * i);
  }
  Result<DtwResult> full = dtw(X, Y);
  ASSERT_TRUE(full);
  std::vector<double> linear(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) linear[static_cast<std::size_t>(i)] = i * (m - 1.0) / (n - 1.0);
  const DtwBand band = DtwBand::around(linear, 12, m);
  Result<DtwResult> banded = dtw(X, Y, band);
  ASSERT_TRUE(banded) << banded.status().message();
  EXPECT_NEAR(banded->distance, full->distance, 1e-9);
  EXPECT_LT(banded->cells, full->cells / 10);
  // A band too narrow for the warp costs more, never less.
  Result<DtwResult> narrow = dtw(X, Y, DtwBand::around(linear, 0, m));
  ASSERT_TRUE(narrow);
  EXPECT_GE(narrow->distance, full->distance);
}

// A plain loop over the band, one cell at a time, with the cost taken directly as |x - y|^2: the
// definition the striped, vectorised kernels must reproduce (penalty and open ends included).
struct PlainDtw {
  double distance;
  WarpPath path;
};
PlainDtw plain_banded_dtw(const RowMatrixXd& X, const RowMatrixXd& Y, const DtwBand& band, double penalty, DtwEnds ends) {
  const int n = static_cast<int>(X.rows()), m = static_cast<int>(Y.rows());
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<std::vector<double>> D(static_cast<std::size_t>(n), std::vector<double>(static_cast<std::size_t>(m), inf));
  std::vector<std::vector<int>> from(static_cast<std::size_t>(n), std::vector<int>(static_cast<std::size_t>(m), -1));
  const auto at = [&](int i, int j) { return i < 0 || j < 0 ? inf : D[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)]; };
  for (int i = 0; i < n; ++i)
    for (int j = band.lo[static_cast<std::size_t>(i)]; j <= band.hi[static_cast<std::size_t>(i)]; ++j) {
      const double c = (X.row(i) - Y.row(j)).squaredNorm();
      double diag = at(i - 1, j - 1);
      if (i == 0 && (j == 0 || ends.open_begin)) diag = 0;  // a start cell
      const double up = at(i - 1, j) + penalty, left = at(i, j - 1) + penalty;
      double best = diag;
      int f = 0;
      if (up < best) { best = up; f = 1; }
      if (left < best) { best = left; f = 2; }
      D[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)] = best + c;
      from[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)] = f;
    }
  int j = m - 1;
  if (ends.open_end) {
    j = band.lo[static_cast<std::size_t>(n - 1)];
    for (int k = j; k <= band.hi[static_cast<std::size_t>(n - 1)]; ++k)
      if (at(n - 1, k) < at(n - 1, j)) j = k;
  }
  PlainDtw out{at(n - 1, j), {}};
  for (int i = n - 1;;) {
    out.path.emplace_back(i, j);
    const int f = from[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)];
    if (i == 0 && f == 0) break;
    if (f == 0) { --i; --j; }
    else if (f == 1) { --i; }
    else { --j; }
  }
  std::reverse(out.path.begin(), out.path.end());
  return out;
}

// Many shapes: single rows and columns, stripes cut short at the end, narrow and wide bands
// with a slope, penalties, open ends; with the kernels this CPU picks and with the portable ones.
TEST(Dtw, StripedKernelsMatchAPlainLoopOverTheBand) {
  std::mt19937 rng(7);
  int compared = 0;
  for (const bool portable : {false, true}) {
    const bool was = detail::dtw_force_portable(portable);
    for (int trial = 0; trial < 300; ++trial) {
      const int n = 1 + static_cast<int>(rng() % 45), m = 1 + static_cast<int>(rng() % 60);
      const int d = 1 + static_cast<int>(rng() % 30);
      const RowMatrixXd X = random_sequence(n, d, rng), Y = random_sequence(m, d, rng);
      const DtwEnds ends{trial % 3 == 1, trial % 4 == 2};
      std::vector<double> centre(static_cast<std::size_t>(n));
      const double offset = std::uniform_real_distribution<double>(-5, 5)(rng);
      for (int i = 0; i < n; ++i) centre[static_cast<std::size_t>(i)] = offset + i * (m - 1.0) / std::max(1, n - 1);
      const int radius = static_cast<int>(rng() % 12);
      const DtwBand band = trial % 5 == 0 ? DtwBand::full(n, m) : DtwBand::around(centre, radius, m, !(ends.open_begin || ends.open_end));
      if ((!ends.open_begin && band.lo[0] != 0) || (!ends.open_end && band.hi.back() != m - 1)) continue;
      const double penalty = trial % 2 == 0 ? 0.0 : 0.7;
      Result<DtwResult> got = dtw(X, Y, band, penalty, ends);
      ASSERT_TRUE(got) << got.status().message();
      const PlainDtw want = plain_banded_dtw(X, Y, band, penalty, ends);
      EXPECT_NEAR(got->distance, want.distance, 1e-9 * (1 + want.distance)) << "trial " << trial << (portable ? " portable" : "");
      EXPECT_EQ(got->path, want.path) << "trial " << trial << (portable ? " portable" : "") << " n=" << n << " m=" << m;
      EXPECT_EQ(got->cells, band.cells());
      ++compared;
    }
    detail::dtw_force_portable(was);
  }
  EXPECT_GT(compared, 400);
}

TEST(Dtw, CostKernelsAgree) {
  if (!detail::dtw_avx2_available()) GTEST_SKIP() << "no AVX2 on this CPU: only the portable kernel runs";
  std::mt19937 rng(8);
  for (const int d : {1, 3, 24, 28, 70}) {
    const RowMatrixXd X = random_sequence(13, d, rng), Y = random_sequence(23, d, rng);
    const Eigen::VectorXd yy = Y.rowwise().squaredNorm();
    for (const int rows : {1, 5, 8})
      for (const int width : {1, 3, 4, 9, 23}) {
        std::vector<double> a(static_cast<std::size_t>(width) * kDtwStripe), b(a.size());
        const int c0 = 23 - width;
        detail::dtw_stripe_costs_portable(X, 13 - rows, rows, Y, yy.data(), c0, width, a.data());
        detail::dtw_stripe_costs_avx2(X, 13 - rows, rows, Y, yy.data(), c0, width, b.data());
        for (int q = 0; q < width; ++q)
          for (int r = 0; r < rows; ++r) {
            const double want = (X.row(13 - rows + r) - Y.row(c0 + q)).squaredNorm();
            const auto k = static_cast<std::size_t>(q * kDtwStripe + r);
            EXPECT_NEAR(a[k], want, 1e-9 * (1 + want));
            EXPECT_NEAR(b[k], want, 1e-9 * (1 + want)) << "d=" << d << " rows=" << rows << " width=" << width;
          }
      }
  }
}

TEST(Dtw, RejectsBadInput) {
  std::mt19937 rng(2);
  const RowMatrixXd X = random_sequence(5, 2, rng), Y = random_sequence(6, 3, rng);
  EXPECT_FALSE(dtw(X, Y));
  DtwBand b = DtwBand::full(5, 6);
  b.lo[3] = 5;  // disconnected
  b.lo[4] = 5;
  b.hi[2] = 2;
  EXPECT_FALSE(dtw(X, random_sequence(6, 2, rng), b));
}

TEST(Cca, FindsTheSharedSubspace) {
  std::mt19937 rng(3);
  std::normal_distribution<double> g(0, 1);
  const int n = 500;
  RowMatrixXd Z = random_sequence(n, 2, rng);  // shared latent signal
  RowMatrixXd X(n, 3), Y(n, 4);
  Eigen::MatrixXd A(2, 3), B(2, 4);
  A << 1, 0.5, -0.3, 0.2, -1, 0.8;
  B << 0.3, 2, 0.1, -1, 1.5, 0.2, -0.7, 0.4;
  X = Z * A;
  Y = Z * B;
  for (int i = 0; i < n; ++i) {
    for (int k = 0; k < 3; ++k) X(i, k) += 0.05 * g(rng);
    for (int k = 0; k < 4; ++k) Y(i, k) += 0.05 * g(rng);
  }
  CcaOptions o;
  o.regularisation = 0;
  o.energy = 1.0;
  Result<CcaResult> r = cca(X, Y, o);
  ASSERT_TRUE(r) << r.status().message();
  ASSERT_GE(r->correlations.size(), 2);
  EXPECT_GT(r->correlations[0], 0.99);
  EXPECT_GT(r->correlations[1], 0.99);
  if (r->correlations.size() > 2) {
    EXPECT_LT(r->correlations[2], 0.3);
  }
  // The projections are unit-variance and correlated as reported.
  const RowMatrixXd px = r->project_x(X), py = r->project_y(Y);
  for (int c = 0; c < 2; ++c) {
    const double vx = px.col(c).squaredNorm() / (n - 1), vy = py.col(c).squaredNorm() / (n - 1);
    EXPECT_NEAR(vx, 1.0, 0.02);
    EXPECT_NEAR(vy, 1.0, 0.02);
    EXPECT_NEAR(px.col(c).dot(py.col(c)) / (n - 1), r->correlations[c], 0.02);
  }
  o.energy = 0.4;
  Result<CcaResult> few = cca(X, Y, o);
  ASSERT_TRUE(few);
  EXPECT_EQ(few->correlations.size(), 1) << "energy 0.4 keeps one of two (nearly) equal directions";
}

// Zhou's toy experiment: X is a 2D curve; Y is an affine map of it with its own time warp, plus a
// third channel of noise. Plain DTW (on Y's first two channels, the only way to give it equal
// dimensions) is misled by the affine map; CTW recovers the warp.
TEST(Ctw, BeatsDtwOnAnAffineMapWithANoiseChannel) {
  std::mt19937 rng(4);
  std::normal_distribution<double> g(0, 1);
  const int n = 240, m = 300;
  auto curve = [](double t) { return Eigen::Vector2d(std::cos(3 * M_PI * t) * (1 + t), std::sin(2 * M_PI * t) * (2 - t)); };
  auto warp_x = [](double s) { return std::pow(s, 1.3); };                          // X time -> curve time
  auto warp_y = [](double s) { return s + 0.08 * std::sin(2 * M_PI * s); };          // Y time -> curve time
  RowMatrixXd X(n, 2), Y(m, 3), Y2(m, 2);
  Eigen::Matrix2d A;
  A << 0.2, -1.8, 1.6, 0.4;  // rotation, anisotropic scale and shear
  for (int i = 0; i < n; ++i) X.row(i) = curve(warp_x(i / (n - 1.0))).transpose();
  for (int j = 0; j < m; ++j) {
    const Eigen::Vector2d p = A * curve(warp_y(j / (m - 1.0))) + Eigen::Vector2d(3, -1);
    Y.row(j) << p.x() + 0.02 * g(rng), p.y() + 0.02 * g(rng), 2.0 * g(rng);
    Y2.row(j) = Y.row(j).head<2>();
  }
  // Ground truth: for each X frame, the Y frame showing the same curve time.
  auto true_j = [&](int i) {
    const double t = warp_x(i / (n - 1.0));
    double lo = 0, hi = 1;
    for (int k = 0; k < 60; ++k) { const double mid = 0.5 * (lo + hi); (warp_y(mid) < t ? lo : hi) = mid; }
    return lo * (m - 1);
  };
  auto error = [&](const WarpPath& p) {
    const std::vector<double> w = warp_centre(p, n);
    double e = 0;
    for (int i = 0; i < n; ++i) e += std::abs(w[static_cast<std::size_t>(i)] - true_j(i));
    return e / n;
  };
  Result<DtwResult> plain = dtw(X, Y2);
  ASSERT_TRUE(plain);
  CtwOptions o;
  o.cca.regularisation = 0.01;
  Result<CtwResult> c = ctw(X, Y, o);
  ASSERT_TRUE(c) << c.status().message();
  expect_legal(c->path, n, m);
  const double e_dtw = error(plain->path), e_ctw = error(c->path);
  std::printf("  mean warp error: DTW %.1f frames, CTW %.1f frames (%d iterations, converged %d)\n", e_dtw, e_ctw,
              c->iterations, c->converged);
  EXPECT_TRUE(c->converged);
  EXPECT_LT(e_ctw, 1.0);
  EXPECT_LT(e_ctw, 0.5 * e_dtw);
}

TEST(Ctw, LinearWarpIsLegal) {
  for (auto [n, m] : {std::pair{5, 5}, std::pair{3, 10}, std::pair{10, 3}, std::pair{1, 4}}) {
    SCOPED_TRACE(std::to_string(n) + "x" + std::to_string(m));
    expect_legal(linear_warp(n, m), n, m);
  }
}

}  // namespace
}  // namespace mvalign
