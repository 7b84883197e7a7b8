// The built-in session, so that a first run needs no data: 60 s of the procedural performer
// (sim/performer) as canonical joint centres in C3D and TRC (100 Hz), seen by one camera at
// 30 fps as detected keypoints (4 px noise, 3% misses, 1% outliers), with the camera's OpenCV
// calibration and the ground truth (true 2D joints and mocap time of every video frame).
// sample_performance() is a 10 s standing Taiji opening for small tests.
#pragma once

#include <filesystem>
#include <vector>

#include "core/camera.hpp"
#include "core/sequence.hpp"
#include "core/status.hpp"

namespace mvalign::app {

MocapSequence sample_performance(double duration_s = 10.0, double rate_hz = 100.0);
CameraCalibration sample_camera();

// Writes sample_mocap.c3d, sample_mocap.trc, sample_keypoints.csv, sample_camera.yml and
// sample_truth.csv (the alignment.csv layout), and with `video` a stick-figure rendering of the
// true joints as sample_video.avi. The video starts 5 s into the mocap.
Result<std::vector<std::filesystem::path>> write_sample_session(const std::filesystem::path& dir, bool video = false);

}  // namespace mvalign::app
