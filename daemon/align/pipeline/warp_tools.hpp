// Pieces both aligners (offline and online) build warps from: mocap joints at fractional
// frames, their projections, DTW paths from warps and back, warp smoothing, camera warm starts.
#pragma once

#include <Eigen/Core>
#include <array>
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

// Local linear fit over +-half rows: sub-frame precision from the integer DTW path. A cliff
// (a repeated or skipped movement) longer than the window survives; its corners round off.
// The result never decreases.
std::vector<double> smooth_warp(const std::vector<double>& w, int half);

// Options for a short local chain from a known pose: cool start, small location steps.
McmcCameraOptions warm_start(const McmcCameraOptions& base, int chains);

double median_of(std::vector<double> v);  // 0 when empty

}  // namespace mvalign
