// A small built-in session so that a first run needs no data: 10 s of a standing performer doing
// the Taiji commencement (arms rise to shoulder height and sink, knees bend), as canonical joint
// centres in C3D and TRC (100 Hz), seen by one camera as a keypoints CSV (30 fps) with its
// OpenCV calibration. mvalign-sim (tests/.. sim/) makes the full-length sessions.
#pragma once

#include <filesystem>
#include <vector>

#include "core/camera.hpp"
#include "core/sequence.hpp"
#include "core/status.hpp"

namespace mvalign::app {

MocapSequence sample_performance(double duration_s = 10.0, double rate_hz = 100.0);
CameraCalibration sample_camera();

// Writes sample_mocap.c3d, sample_mocap.trc, sample_keypoints.csv and sample_camera.yml.
Result<std::vector<std::filesystem::path>> write_sample_session(const std::filesystem::path& dir);

}  // namespace mvalign::app
