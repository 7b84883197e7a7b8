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
