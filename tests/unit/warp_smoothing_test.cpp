#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "align/pipeline/warp_tools.hpp"

namespace mvalign {
namespace {

double rms(const std::vector<double>& a, const std::vector<double>& b) {
  double s = 0;
  for (std::size_t i = 0; i < a.size(); ++i) s += (a[i] - b[i]) * (a[i] - b[i]);
  return std::sqrt(s / static_cast<double>(a.size()));
}

// A tempo that changes over seconds (30 fps rows), as a DTW path gives it: whole rows, and a
// wander of +-2 rows inside the cost's valley that changes every few frames.
struct Path {
  std::vector<double> truth, path;
};
Path wandering_path(int rows, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> wander(-2, 2);
  Path p;
  double y = 10;
  int offset = 0;
  for (int r = 0; r < rows; ++r) {
    y += 1.0 + 0.15 * std::sin(r / 90.0);
    if (r % 4 == 0) offset = wander(rng);
    p.truth.push_back(y);
    p.path.push_back(std::round(y) + offset);
  }
  return p;
}

TEST(WarpSmoothing, TakesTheWanderOutOfADtwPath) {
  const Path p = wandering_path(900, 3);
  const std::vector<double> smooth = smooth_warp(p.path, 22, 3.0);
  const double before = rms(p.path, p.truth), after = rms(smooth, p.truth);
  std::printf("  rms from the true warp: path %.2f rows, smoothed over +-22: %.2f\n", before, after);
  EXPECT_LT(after, 0.5 * before);
  for (std::size_t i = 1; i < smooth.size(); ++i) ASSERT_GE(smooth[i], smooth[i - 1]) << "never decreases";
}

TEST(WarpSmoothing, KeepsALineAndACliff) {
  std::vector<double> line, cliff;
  for (int r = 0; r < 300; ++r) {
    line.push_back(5 + 1.1 * r);
    cliff.push_back(r < 150 ? r : r + 120.0);  // a repeated movement: 4 s of mocap skipped over
  }
  const std::vector<double> l = smooth_warp(line, 22, 3.0), c = smooth_warp(cliff, 22, 3.0);
  for (int r = 0; r < 300; ++r) ASSERT_NEAR(l[static_cast<std::size_t>(r)], line[static_cast<std::size_t>(r)], 1e-9) << "row " << r;
  // Both sides of the jump keep their own line up to the row before it.
  for (int r = 0; r < 300; ++r) ASSERT_NEAR(c[static_cast<std::size_t>(r)], cliff[static_cast<std::size_t>(r)], 1e-9) << "row " << r;
}

TEST(WarpSmoothing, OneRowWithinABoundedSpan) {
  // The live aligner's use: a span of committed rows [first, last], the row near its end.
  std::vector<double> w;
  for (int r = 0; r < 100; ++r) w.push_back(2.0 * r + (r % 2 ? 1 : -1));  // +-1 row about a line
  const auto at = [&](int r) { return w[static_cast<std::size_t>(r)]; };
  EXPECT_NEAR(smoothed_warp_at(at, 0, 99, 50, 10, 3.0), 100.0, 0.1);
  EXPECT_NEAR(smoothed_warp_at(at, 40, 60, 60, 10, 3.0), 120.0, 0.3) << "a span cut at its last row";
  EXPECT_DOUBLE_EQ(smoothed_warp_at(at, 0, 99, 50, 0, 3.0), w[50]) << "no smoothing";
  EXPECT_DOUBLE_EQ(smoothed_warp_at(at, 50, 50, 50, 10, 3.0), w[50]) << "a span of one row";
}

}  // namespace
}  // namespace mvalign
