// A line through points of which some may be far off it: the warp between two recordings of one
// performance (offline, and the live warp lock), where the DTW's path strays in slow stretches and
// a few frames may be wrong by seconds. Least squares on the points within a few robust sd of the
// current fit, from a start that is itself robust (or plain least squares where the points are
// known to be clean).
#pragma once

#include <vector>

namespace mvalign {

struct RobustLineOptions {
  int passes = 3;            // refits on the points within the cut
  double sd_cut = 3;         // the cut: sd_cut x the robust sd of the kept residuals ...
  double min_cut = 0;        // ... but never less than this (in y units)
  // Start from the median slope of point pairs half the span apart and the median intercept
  // (up to a quarter of the points may be anywhere); false: from least squares on all.
  bool robust_start = true;
};

struct RobustLine {
  double a = 0, b = 1;       // y = a + b x
  double sd = 0;             // 1.4826 x the median |residual| of the kept points
  double cut = 0;            // the last cut applied
  double inlier_share = 0;   // points within the cut
  int count = 0;             // points fitted
  double at(double x) const { return a + b * x; }
};

// x in increasing order. Fewer than 2 points: slope 1 through the one point (or the origin).
RobustLine fit_robust_line(const std::vector<double>& x, const std::vector<double>& y, const RobustLineOptions& options = {});

}  // namespace mvalign
