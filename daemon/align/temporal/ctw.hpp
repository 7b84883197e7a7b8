// Canonical time warping (Zhou & De la Torre 2009): alternate CCA on the currently paired frames
// and DTW between the canonical projections, until the warp stops changing. X and Y may have
// different dimensions (projected mocap joints vs detected joints, or anything else).
#pragma once

#include "align/temporal/cca.hpp"
#include "align/temporal/dtw.hpp"

namespace mvalign {

struct CtwOptions {
  CcaOptions cca;
  int max_iterations = 25;          // as Zhou's toolbox
  // Stop when the warp moves by at most this, averaged over X frames [Y frames]. Zhou stops at a
  // path difference of 0.01 of his normalised measure; alternations here settle to a few
  // hundredths of a frame and then dither (toy test: 0.02-0.05), so the default sits above that.
  double converged_change = 0.05;
  int band_radius = 0;              // > 0: DTW within this many Y frames of the previous warp
  // Penalty on non-diagonal DTW steps, as a multiple of the mean canonical-space cost per cell
  // along the previous warp (0: Zhou's plain DTW). For sequences sampled at one rate.
  double step_penalty = 0;
  DtwEnds ends;                     // open ends: X aligns to a part of Y
  Status check() const;
};

struct CtwResult {
  WarpPath path;
  int iterations = 0;
  bool converged = false;
  std::vector<double> warp_changes;  // per iteration [Y frames]
  CcaResult cca;                     // of the final pairing
  double distance = 0;               // DTW cost in the canonical space
};

// `initial` defaults to the uniform linear warp from (0, 0) to (n-1, m-1).
Result<CtwResult> ctw(const RowMatrixXd& X, const RowMatrixXd& Y, const CtwOptions& options = {},
                      const WarpPath* initial = nullptr);

// The straight warp from (0, 0) to (n-1, m-1) as a DTW-legal path.
WarpPath linear_warp(int n, int m);

}  // namespace mvalign
