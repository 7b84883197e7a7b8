// Pieces both aligners (offline and online) build warps from: mocap joints at fractional
// frames, their projections, DTW paths from warps and back, warp smoothing, camera warm starts.
#pragma once

#include <Eigen/Core>
#include <array>
#include <functional>
#include <vector>

#include "align/spatial/camera_pose.hpp"
#include "align/temporal/dtw.hpp"
#include "core/camera.hpp"
#include "core/sequence.hpp"

namespace mvalign {

// Linear interpolation of mocap joints at a fractional frame, clamped to the sequence (or to its
// first `frame_limit` frames, if >= 0: a live sequence as it was earlier); false where a needed
// sample is missing.
bool mocap_joints_at(const MocapSequence& m, double frame, std::array<Eigen::Vector3d, kJointCount>* joints,
                     std::array<bool, kJointCount>* valid, int frame_limit = -1);

// The head's mean height over the frames that have it (0 when none has) [m].
double mean_head_height_m(const MocapSequence& m);

// Linear interpolation over runs of missing samples up to `max_gap` frames, per joint.
MocapSequence fill_mocap_gaps(const MocapSequence& in, int max_gap);

struct Projected {
  std::array<Eigen::Vector2d, kJointCount> px = zero_per_joint<Eigen::Vector2d>();
  std::array<bool, kJointCount> ok{};
};
// The mocap joints at a fractional frame through a camera [px] (frame_limit as above).
Projected project_at(const MocapSequence& m, const CameraCalibration& cam, double frame, int frame_limit = -1);

// A DTW-legal path through the cells nearest a warp given as a fractional Y index per X row.
WarpPath path_from_warp(const std::vector<double>& w, int m);

// The warp at row `at` from a line fitted over rows [at - half, at + half] within [first, last]
// (`w(row)`: the warp there). Where the warp jumps inside that span (a repeated or skipped
// movement: the fit's rms residual above `cliff_rows`), the fit over the side of `at` that
// follows it better, [at - half, at] or [at, at + half]: the cliff keeps its corners.
double smoothed_warp_at(const std::function<double(int)>& w, int first, int last, int at, int half, double cliff_rows);

// smoothed_warp_at over every row, never decreasing: sub-frame precision from the integer DTW
// path, and a warp that does not wander inside the cost's valley from frame to frame.
std::vector<double> smooth_warp(const std::vector<double>& w, int half, double cliff_rows);

// Options for a short local chain from a known pose: cool start, small location steps.
McmcCameraOptions warm_start(const McmcCameraOptions& base, int chains);

double median_of(std::vector<double> v);  // 0 when empty

}  // namespace mvalign
