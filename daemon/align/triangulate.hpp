// Linear (DLT) triangulation of one point seen by several calibrated cameras.
#pragma once

#include <Eigen/Core>
#include <span>

#include "core/camera.hpp"

namespace mvalign {

struct Observation2 {
  const CameraCalibration* camera = nullptr;
  Eigen::Vector2d pixel;      // distorted pixel coordinates [px]
  double weight = 1;          // e.g. detector confidence
};

// Point in world [m] minimising the algebraic error of the weighted DLT system, after
// undistorting each observation. Needs two or more observations from distinct cameras.
bool triangulate_dlt(std::span<const Observation2> observations, Eigen::Vector3d* point_in_world);

}  // namespace mvalign

#include <vector>

#include "core/sequence.hpp"
#include "core/status.hpp"

namespace mvalign {

struct TriangulateOptions {
  double min_confidence = 0.3;      // detections below this are not used
  double max_reprojection_px = 25;  // a view this far from the point of the others is dropped (a swap, a wrong person)
  Status check() const;
};

// 3D joints from synchronised calibrated views: views[k] seen through cameras[k], rows matched by
// video frame number. Mocap frame f is video frame f (at f / rate_hz, so a --sync alignment of
// any of the views starts at offset 0); a joint needs two views that agree within
// max_reprojection_px, else it is missing there.
Result<MocapSequence> triangulate_views(const std::vector<const KeypointSequence*>& views, const std::vector<const CameraCalibration*>& cameras,
                                        double rate_hz, const TriangulateOptions& options = {});

}  // namespace mvalign
