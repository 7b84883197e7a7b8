#include <gtest/gtest.h>

#include <cmath>

#include "align/pipeline/subframe_shift.hpp"

namespace mvalign {
namespace {

TEST(SubframeShift, FindsTheMinimumBetweenTheTriedShifts) {
  const double truth = 0.37;  // [frames]; the tried shifts are multiples of 1.5 / 8
  const double s = best_shift([&](double x) { return 100 + 10 * (x - truth) * (x - truth); }, 1.5);
  EXPECT_NEAR(s, truth, 0.01);
}

TEST(SubframeShift, AFlatCostMeansNoShift) {
  // 0.1 % better at the best shift: below what is taken as a real gain.
  EXPECT_EQ(best_shift([](double x) { return 1000 + 0.4 * (x - 0.9) * (x - 0.9); }, 1.5), 0.0);
}

TEST(SubframeShift, StopsAtTheEdgeOfTheRange) {
  EXPECT_DOUBLE_EQ(best_shift([](double x) { return 100 + (x - 3) * (x - 3); }, 1.5), 1.5);
  EXPECT_DOUBLE_EQ(best_shift([](double x) { return 100 + (x + 3) * (x + 3); }, 1.5), -1.5);
  EXPECT_EQ(best_shift([](double x) { return x; }, 0.0), 0.0) << "no range: no shift";
}

TEST(SubframeShift, TheGridAndTheChoiceFromItAreBestShiftInTwoParts) {
  const auto cost = [](double x) { return 50 + 4 * (x + 0.61) * (x + 0.61); };
  const std::vector<double> grid = shift_grid(1.5);
  ASSERT_EQ(grid.size(), 17u);
  EXPECT_DOUBLE_EQ(grid.front(), -1.5);
  EXPECT_DOUBLE_EQ(grid[8], 0.0);
  EXPECT_DOUBLE_EQ(grid.back(), 1.5);
  std::vector<double> costs;
  for (double g : grid) costs.push_back(cost(g));
  EXPECT_DOUBLE_EQ(best_shift_of(costs, 1.5), best_shift(cost, 1.5));
  EXPECT_NEAR(best_shift_of(costs, 1.5), -0.61, 0.01);
}

TEST(SubframeShift, FitCostIsAfterTheMedianOffsetAndClamped) {
  std::array<Eigen::Vector2d, kJointCount> detected, projected;
  std::array<bool, kJointCount> usable{};
  for (int j = 0; j < kJointCount; ++j) {
    const auto k = static_cast<std::size_t>(j);
    projected[k] = {100.0 + 10 * j, 200.0 - 5 * j};
    detected[k] = projected[k] + Eigen::Vector2d(7, -4);  // the frame's offset: costs nothing
    usable[k] = true;
  }
  detected[3] += Eigen::Vector2d(3, 4);     // 5 px off the offset
  detected[9] += Eigen::Vector2d(500, 0);   // an outlier: clamped
  EXPECT_NEAR(offset_fit_cost(detected, projected, usable, 100.0), 5.0 + 100.0, 1e-9);
  usable[9] = false;
  EXPECT_NEAR(offset_fit_cost(detected, projected, usable, 100.0), 5.0, 1e-9) << "unusable joints do not count";
  usable.fill(false);
  usable[0] = usable[1] = true;
  EXPECT_EQ(offset_fit_cost(detected, projected, usable, 100.0), 0.0) << "under 3 joints: no offset to fit";
}

}  // namespace
}  // namespace mvalign
