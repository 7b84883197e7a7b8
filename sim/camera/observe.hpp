// A camera watching a performance: the canonical joints of `mocap` at given mocap times,
// projected through `camera` and detected with a simple noise model. (The detector model of the
// paper's CPM column, with per-joint bias, self-occlusion and swaps, comes with the simulator.)
#pragma once

#include <cstdint>
#include <vector>

#include "core/camera.hpp"
#include "core/sequence.hpp"

namespace mvalign::sim {

struct DetectorNoise {
  double sd_px = 4.0;            // isotropic Gaussian noise per coordinate [px]
  double miss_probability = 0.03;
  double outlier_probability = 0.01;  // replaced by a uniform random pixel
  float confidence = 0.8f;
  float outlier_confidence = 0.4f;
};

struct Observation {
  KeypointSequence detected;     // what a detector reports
  KeypointSequence truth;        // true projections (confidence 1; 0 behind the camera or outside the image)
};

// One video frame per entry of mocap_time_s [s on the mocap clock], numbered 0, 1, ...
Observation observe(const MocapSequence& mocap, const CameraCalibration& camera, const std::vector<double>& mocap_time_s,
                    double video_rate_hz, const DetectorNoise& noise, std::uint32_t seed);

// A camera at `centre` looking at `target`, upright (world Z up is image up).
CameraCalibration look_at(const Intrinsics& intrinsics, const Eigen::Vector3d& centre, const Eigen::Vector3d& target);

}  // namespace mvalign::sim
